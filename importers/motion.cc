// The motion model: see motion.h.
#include "importers/motion.h"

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

}  // namespace mocapdb
