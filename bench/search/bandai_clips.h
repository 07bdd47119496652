// File: bench/search/bandai_clips.h
//
// The Bandai Namco clips of ../shared/data for the search benches: each readable clip with its
// file. When the folder is missing, prints "skipped: <folder> not found" and returns nothing, and
// the bench exits 0 (a bench never fails for want of the shared data). Header-only; needs
// MOCAPDB_SHARED_DATA (bench/CMakeLists.txt defines it).
#ifndef MOCAPDB_BENCH_SEARCH_BANDAI_CLIPS_H_
#define MOCAPDB_BENCH_SEARCH_BANDAI_CLIPS_H_

#include <cstdio>
#include <filesystem>
#include <optional>
#include <utility>
#include <vector>

#include "importers/motion_files.h"
#include "model/motion.h"

namespace mocapdb::bench {

struct BandaiClip {
  std::filesystem::path file;
  Motion motion;
};

inline std::optional<std::vector<BandaiClip>> ReadBandaiClips() {
  const std::filesystem::path data =
      std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
  auto found = FindMotionFiles({data});
  if (!std::filesystem::is_directory(data) || !found.ok()) {
    std::printf("skipped: %s not found\n", data.c_str());
    return std::nullopt;
  }
  std::vector<BandaiClip> clips;
  for (const auto& file : found->motions) {
    auto motion = ReadMotionFile(file);
    if (motion.ok()) clips.push_back({file, std::move(motion).value()});
  }
  return clips;
}

}  // namespace mocapdb::bench

#endif  // MOCAPDB_BENCH_SEARCH_BANDAI_CLIPS_H_
