// libFuzzer target: importers/bvh_reader.h ParseBvh on arbitrary bytes. Any input must give a
// Motion or an error Status, never a crash, a sanitizer report, a hang or unbounded memory; a
// Motion must hold the shapes the header promises (channels frames x channel_count, positions
// frames x 3 * joints, parents before children). Seeds: fuzz/corpus/bvh_reader and the Bandai
// Namco clips (scripts/fuzz.sh).
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "importers/bvh_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  mocapdb::Result<mocapdb::Motion> motion = mocapdb::ParseBvh(text, "fuzz.bvh");
  if (!motion.ok()) {
    if (motion.status().message().empty()) std::abort();  // every error says what is wrong
    return 0;
  }
  const mocapdb::Skeleton& skeleton = motion->skeleton;
  const int joints = skeleton.joint_count();
  if (motion->frame_count < 1 || joints < 1) std::abort();
  if (motion->channels.size() !=
      static_cast<size_t>(motion->frame_count) * static_cast<size_t>(skeleton.channel_count())) {
    std::abort();
  }
  if (motion->positions.rows() != motion->frame_count || motion->positions.cols() != 3 * joints) {
    std::abort();
  }
  for (int j = 0; j < joints; ++j) {
    if (skeleton.joints[j].parent >= j) std::abort();
  }
  if (!(motion->frame_rate_hz > 0)) std::abort();
  return 0;
}
