// The motion model: see motion.h.
#include "model/motion.h"

#include <string>

#include "model/status.h"

namespace mocapdb {

std::string_view ChannelTypeName(ChannelType type) {
  switch (type) {
    case ChannelType::kXPosition:
      return "Xposition";
    case ChannelType::kYPosition:
      return "Yposition";
    case ChannelType::kZPosition:
      return "Zposition";
    case ChannelType::kXRotation:
      return "Xrotation";
    case ChannelType::kYRotation:
      return "Yrotation";
    case ChannelType::kZRotation:
      return "Zrotation";
  }
  return "?";
}

int Skeleton::channel_count() const {
  int n = 0;
  for (const Joint& j : joints) n += static_cast<int>(j.channels.size());
  return n;
}

int Skeleton::channel_offset(int j) const {
  int n = 0;
  for (int i = 0; i < j; ++i) n += static_cast<int>(joints[i].channels.size());
  return n;
}

int Skeleton::FindJoint(std::string_view name) const {
  for (int i = 0; i < joint_count(); ++i) {
    if (joints[i].name == name) return i;
  }
  return -1;
}

Result<Motion> SliceFrames(const Motion& motion, int first, int last) {
  if (first < 0 || last < first || last >= motion.frame_count) {
    return Status::InvalidArgument(
        motion.name, "frame range " + std::to_string(first) + ":" + std::to_string(last) +
                         " is outside 0:" + std::to_string(motion.frame_count - 1));
  }
  Motion out;
  out.name = motion.name;
  out.source = motion.source;
  out.format = motion.format;
  out.skeleton = motion.skeleton;
  out.frame_rate_hz = motion.frame_rate_hz;
  out.labels = motion.labels;
  out.frame_count = last - first + 1;
  const size_t per_frame = static_cast<size_t>(motion.skeleton.channel_count());
  if (motion.channels.size() == per_frame * motion.frame_count) {
    out.channels.assign(motion.channels.begin() + first * per_frame,
                        motion.channels.begin() + (last + 1) * per_frame);
  }
  if (motion.positions.rows() == motion.frame_count) {
    out.positions = motion.positions.middleRows(first, out.frame_count);
  }
  return out;
}

}  // namespace mocapdb
