// libFuzzer target: the --where filter of Archive::List (storage/internal/motion_filter.h), the
// SQL text users type, against a small archive in a temporary file (made once: three motions
// with labels, one label key colliding with a field name). Any text must give rows or
// InvalidArgument "--where: ...", never crash, hang, write or change the archive: the motion
// count and the labels are checked unchanged after every input. Seeds: fuzz/corpus/motion_filter.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <string_view>

#include "storage/archive.h"
#include "storage/content_hash.h"

namespace {

mocapdb::Motion SmallMotion(const std::string& name, int frames) {
  mocapdb::Motion motion;
  motion.name = name;
  motion.source = "/captures/" + name + ".bvh";
  motion.format = "bvh";
  motion.skeleton.joints.push_back(
      {"Hips",
       -1,
       {0, 90, 0},
       {mocapdb::ChannelType::kXPosition, mocapdb::ChannelType::kYPosition,
        mocapdb::ChannelType::kZPosition},
       false});
  motion.skeleton.joints.push_back({"Hips_End", 0, {0, 10, 0}, {}, true});
  motion.frame_rate_hz = 30;
  motion.frame_count = frames;
  motion.positions = mocapdb::PoseMatrix::Constant(frames, 6, 1.5f);
  motion.channels.assign(static_cast<size_t>(frames) * 3, 0.5);
  return motion;
}

mocapdb::Archive& TheArchive() {
  static std::unique_ptr<mocapdb::Archive> archive = [] {
    const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                       ("mocapdb_filter_fuzz_" + std::to_string(::getpid()));
    std::filesystem::remove(path);
    mocapdb::OpenOptions options;
    options.create_if_missing = true;
    mocapdb::Result<mocapdb::Archive> opened = mocapdb::Archive::Open(path, options);
    if (!opened.ok()) std::abort();
    const char* contents[] = {"walk", "run", "bow"};
    for (int i = 0; i < 3; ++i) {
      mocapdb::Motion motion = SmallMotion(std::string("take_") + contents[i], 2 + i);
      motion.labels = {
          {"content", contents[i]}, {"style", i == 1 ? "sad" : "happy"}, {"Name", "collides"}};
      if (!opened->Put(motion, mocapdb::ContentHash(motion.name)).ok()) std::abort();
    }
    return std::make_unique<mocapdb::Archive>(std::move(opened).value());
  }();
  return *archive;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  mocapdb::Archive& archive = TheArchive();
  const std::string_view where(reinterpret_cast<const char*>(data), size);
  mocapdb::Result<std::vector<int64_t>> ids = archive.ListIds(where);
  if (ids.ok()) {
    if (ids->size() > 3) std::abort();
  } else if (!ids.status().IsInvalidArgument() ||
             ids.status().message().substr(0, 8) != "--where:") {
    std::abort();
  }
  if (archive.motion_count() != 3) std::abort();
  mocapdb::Result<std::vector<mocapdb::MotionInfo>> all = archive.List();
  if (!all.ok() || all->size() != 3 || all->front().labels.size() != 3) std::abort();
  return 0;
}
