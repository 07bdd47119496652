// File: model/motion.h
//
// The motion model every layer shares: a Skeleton (joints with names, parents, rest offsets and
// channel layouts) and a Motion (frame rate, raw channel values per frame, and the world position
// of every joint in every frame, computed by forward kinematics). Importers produce Motions; the
// engine reads only `positions`; storage persists all of it.
//
// Conventions: frames are rows, row-major. A pose row is (x0, y0, z0, x1, y1, z1, ...) in joint
// order, in the file's length unit (Bandai Namco BVH: centimetres, Y up). End Sites are joints of
// their own (flag `end_site`, no channels), so hands, feet and head ends have positions too.
// A missing value (a gap in marker data) is NaN in `positions`; importers of complete formats
// never produce NaN. Plain data: copyable, thread-compatible.
#ifndef MOCAPDB_MODEL_MOTION_H_
#define MOCAPDB_MODEL_MOTION_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace mocapdb {

// Poses: one frame per row, 3 floats per joint, row-major (house rule 12).
using PoseMatrix = Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// One channel of a joint. Persistent: the values are stored in archives, never renumber.
enum class ChannelType : std::uint8_t {
  kXPosition = 0,
  kYPosition = 1,
  kZPosition = 2,
  kXRotation = 3,
  kYRotation = 4,
  kZRotation = 5,
};

// "Xposition", "Zrotation", ... as BVH spells them.
std::string_view ChannelTypeName(ChannelType type);
inline bool IsPosition(ChannelType t) { return static_cast<int>(t) <= 2; }
// 0 for X, 1 for Y, 2 for Z.
inline int ChannelAxis(ChannelType t) { return static_cast<int>(t) % 3; }

struct Joint {
  std::string name;                       // unique within the skeleton; End Sites: "<parent>_End"
  int parent = -1;                        // index of the parent joint, -1 for the root
  std::array<double, 3> offset{0, 0, 0};  // rest translation from the parent, file units
  std::vector<ChannelType> channels;      // in file order; rotations are applied in this order
  bool end_site = false;                  // an End Site: no channels, a position only
};

struct Skeleton {
  // Parents come before children (index order is a valid traversal order).
  std::vector<Joint> joints;

  int joint_count() const { return static_cast<int>(joints.size()); }
  // Total channels over all joints: the number of values per frame.
  int channel_count() const;
  // Index of the first channel of joint `j` within a frame's values.
  int channel_offset(int j) const;
  // Index of the joint with this exact name, or -1.
  int FindJoint(std::string_view name) const;
};

// Metadata as key/value labels ("content" -> "walk"); ordered for stable output.
using Labels = std::map<std::string, std::string>;

struct Motion {
  std::string name;    // display name, usually the file stem ("dataset-1_walk_normal_001")
  std::string source;  // where it came from (a path), for messages and updates
  std::string format;  // "bvh", "asf/amc", "c3d", ...
  Skeleton skeleton;
  double frame_rate_hz = 0;  // frames per second (BVH: 1 / Frame Time)
  int frame_count = 0;
  // Raw channel values: frame_count rows of skeleton.channel_count() values, row-major, in the
  // file's units (degrees for rotations). Kept so that a motion can be exported again.
  std::vector<double> channels;
  // World positions: frame_count x (3 * joint_count).
  PoseMatrix positions;
  Labels labels;

  int joint_count() const { return skeleton.joint_count(); }
  double duration_s() const { return frame_rate_hz > 0 ? frame_count / frame_rate_hz : 0.0; }
};

// Returns frames [first, last] (0-based, inclusive) of `motion` as a motion of its own (channels,
// positions and metadata copied). InvalidArgument when the range is empty or out of bounds.
class Status;
template <typename T>
class Result;
Result<Motion> SliceFrames(const Motion& motion, int first, int last);

}  // namespace mocapdb

#endif  // MOCAPDB_MODEL_MOTION_H_
