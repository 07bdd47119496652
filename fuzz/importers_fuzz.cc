// libFuzzer target: the other importers of importers/ on arbitrary bytes. The first byte picks
// the reader (modulo 4): 0 TRC (ParseTrc), 1 C3D (ParseC3d), 2 ASF (ParseAsf), 3 AMC (ParseAmc
// against a small fixed ASF skeleton parsed once); the rest is the file. Each must give a Motion
// (or skeleton) or an error Status with a message, never a crash, a sanitizer report, a hang or
// memory beyond what the input can justify; a Motion must have positions of frames x 3 * joints.
// Seeds: fuzz/corpus/importers (small hand-written files, selector byte first) and, added by
// scripts/fuzz.sh at run time, the TRC and small C3D samples of ../shared/data.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "importers/asf_amc_reader.h"
#include "importers/c3d_reader.h"
#include "importers/trc_reader.h"

namespace {

constexpr std::string_view kSkeleton =
    ":version 1.10\n:name fuzz\n:units\n  mass 1.0\n  length 1.0\n  angle deg\n"
    ":root\n  order TX TY TZ RX RY RZ\n  axis XYZ\n  position 0 0 0\n  orientation 0 0 0\n"
    ":bonedata\n  begin\n    id 1\n    name lfemur\n    direction 0 -1 0\n    length 7\n"
    "    axis 0 0 20 XYZ\n    dof rx ry rz\n    limits (-160 20) (-70 70) (-60 70)\n  end\n"
    "  begin\n    id 2\n    name ltibia\n    direction 0 -1 0\n    length 7\n"
    "    axis 0 0 20 XYZ\n    dof rx\n    limits (-10 170)\n  end\n"
    ":hierarchy\n  begin\n    root lfemur\n    lfemur ltibia\n  end\n";

void CheckMotion(const mocapdb::Result<mocapdb::Motion>& motion) {
  if (!motion.ok()) {
    if (motion.status().message().empty()) std::abort();
    return;
  }
  const int joints = motion->skeleton.joint_count();
  if (motion->positions.rows() != motion->frame_count || motion->positions.cols() != 3 * joints) {
    std::abort();
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
  switch (data[0] % 4) {
    case 0:
      CheckMotion(mocapdb::ParseTrc(bytes, "fuzz.trc"));
      break;
    case 1:
      CheckMotion(mocapdb::ParseC3d(bytes, "fuzz.c3d"));
      break;
    case 2: {
      mocapdb::Result<mocapdb::AsfSkeleton> skeleton = mocapdb::ParseAsf(bytes, "fuzz.asf");
      if (!skeleton.ok() && skeleton.status().message().empty()) std::abort();
      break;
    }
    default: {
      static const mocapdb::AsfSkeleton skeleton = [] {
        mocapdb::Result<mocapdb::AsfSkeleton> parsed = mocapdb::ParseAsf(kSkeleton, "fixed.asf");
        if (!parsed.ok()) std::abort();
        return std::move(parsed).value();
      }();
      CheckMotion(mocapdb::ParseAmc(bytes, "fuzz.amc", skeleton));
      break;
    }
  }
  return 0;
}
