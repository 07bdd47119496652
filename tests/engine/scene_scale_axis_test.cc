// A clip exported at another scale and up axis compares as the same motion (issue 19): Blender
// (tests/importers/blender/bvh_export.py) writes a Bandai walk as binary FBX at 0.01x its size
// with Z up; imported (importers/assimp_reader.h converts FBX units and axes), it is compared on
// the cross-rig preparation (canonical joints, 30 Hz, body scale) with 39 BVH clips (every walk
// of dataset-1 and the first "active" take of every other content) and is its own best match
// under A-LTK and DTW. Measured: A-LTK 0.99247 for its BVH; DTW -2.3e-05.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "engine/prepare.h"
#include "engine/scorer.h"
#include "importers/motion_files.h"
#include "tests/testing/blender.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

namespace fs = std::filesystem;
const fs::path kBandai = fs::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";

PrepareOptions CrossRigOptions() {
  PrepareOptions o;
  o.canonical = true;
  o.normalize.resample_hz = 30;
  o.normalize.body_scale = true;
  return o;
}

TEST(SceneScaleAxisTest, ClipAtAHundredthWithZUpIsItsOwnBestMatch) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  MOCAPDB_REQUIRE_BLENDER();
  const fs::path clip = kBandai / "dataset-1_walk_active_001.bvh";
  const fs::path dir = fs::temp_directory_path() / ("mocapdb_axis_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path fbx = dir / "walk_small_zup.fbx";
  // Blender's metres per BVH unit: 0.01 would be the clip's size; 0.0001 is a hundredth of it.
  const testing::CommandResult r = testing::RunBlender(
      "tests/importers/blender/bvh_export.py",
      testing::ShellQuote(clip.string()) + " " + testing::ShellQuote(fbx.string()) + " 0.0001 Z");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::string fbx_bytes, ReadFileBytes(fbx));
  fs::remove_all(dir);
  EXPECT_NE(fbx_bytes.find("UpAxis"), std::string::npos);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion query, ParseMotion(fbx_bytes, fbx));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion original, ReadMotionFile(clip));
  // The import is the clip at a hundredth, Y up: the hips' height is 1/100 of the BVH's.
  const int hips = query.skeleton.FindJoint("Hips");
  ASSERT_GE(hips, 0);
  EXPECT_NEAR(query.positions(0, 3 * hips + 1),
              original.positions(0, 3 * original.skeleton.FindJoint("Hips") + 1) / 100, 1e-3);

  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kBandai)) {
    const std::string name = e.path().filename().string();
    const bool walk = name.find("_walk_") != std::string::npos;
    const bool first_active = name.find("_active_001.bvh") != std::string::npos;
    if (e.path().extension() == ".bvh" && (walk || first_active)) {
      files.push_back(e.path());
    }
  }
  std::sort(files.begin(), files.end());
  ASSERT_GE(files.size(), 10u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared q, Prepare(query, CrossRigOptions()));
  for (const Measure measure : {Measure::kAltk, Measure::kDtw}) {
    double best = -1e300;
    std::string best_name;
    for (const fs::path& f : files) {
      MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(f));
      MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared p, Prepare(m, CrossRigOptions()));
      const MatchScore s =
          ScoreSequences(measure, SequenceFor(q, measure), SequenceFor(p, measure), ScoreOptions{});
      if (s.score > best) best = s.score, best_name = m.name;
    }
    std::cout << "[ figures ] " << MeasureName(measure) << ": best of " << files.size() << " is "
              << best_name << " (" << best << ")\n";
    EXPECT_EQ(best_name, "dataset-1_walk_active_001") << MeasureName(measure);
  }
}

}  // namespace
}  // namespace mocapdb::engine
