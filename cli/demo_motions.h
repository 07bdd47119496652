// File: cli/demo_motions.h
//
// A small labelled motion set made from nothing, so the README's demo runs on any machine: a
// procedural 21-joint humanoid (BVH rig: Hips with 6 channels, the rest ZXY rotations, End Sites
// at the head, hands and toes) doing four distinct movements (walk, wave, squat, punch), each in
// four styles that change speed, amplitude or add noise. Every motion is a real BVH text written by
// importers' BvhWriter, so the demo goes through the same importer as real data.
// Deterministic for a seed; thread-compatible.
#ifndef MOCAPDB_CLI_DEMO_MOTIONS_H_
#define MOCAPDB_CLI_DEMO_MOTIONS_H_

#include <string>
#include <vector>

#include "model/motion.h"

namespace mocapdb::cli {

struct DemoMotion {
  std::string content;  // walk | wave | squat | punch
  std::string style;    // normal | fast | big | noisy
  int take = 1;
  Motion motion;  // name "demo_<content>_<style>_<take 3 digits>", 30 fps, 3-4 s
};

// The contents and styles generated, in order.
const std::vector<std::string>& DemoContents();
const std::vector<std::string>& DemoStyles();

// One motion per content, style and take (1..takes).
std::vector<DemoMotion> MakeDemoMotions(unsigned seed, int takes);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_DEMO_MOTIONS_H_
