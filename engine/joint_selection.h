// File: engine/joint_selection.h
//
// Which joints a comparison uses, and where the body's pelvis is. A JointSelection names a body
// part group (all, full body, upper body, lower body, arms, legs) or an explicit list of joint
// names; ResolveJoints turns it into joint indices of one skeleton. Groups are resolved from the
// joint names of common rigs, so one selection works across the archive's files:
//
//   Bandai Namco: joint_Root Hips Spine Chest Neck Head Shoulder_L UpperArm_L LowerArm_L Hand_L
//                 UpperLeg_L LowerLeg_L Foot_L Toes_L (and _R)
//   CMU (ASF and the cgspeed BVH): Hips LHipJoint LeftHip LeftKnee LeftAnkle LeftToe lowerback
//                 Chest Chest2 lowerneck Neck Head LeftCollar LeftShoulder LeftElbow LeftWrist
//                 lhand LFingers LThumb; or LeftUpLeg LeftLeg LeftFoot LeftToeBase LeftArm ...
//   Mixamo:       the same words behind a "mixamorig:" prefix.
//
// How a name is classified (case-insensitive): a namespace prefix up to ':' or '|' is dropped; a
// side is taken from "Left"/"Right" at the start, "_L"/".L"/"-L"/" L" (or "_Left") at the end,
// "L_"/"L." at the start, or a single L/R glued to a limb word ("LHipJoint", "lhand", "lfemur").
// The rest is matched against body-part words: leg words (leg, thigh, knee, shin, calf, ankle,
// foot, toe, heel, and "hip" with a side), arm words (arm, shoulder, collar, clavicle, elbow,
// wrist, hand, finger, thumb, index, middle, ring, pinky, palm), the pelvis (hip/hips/pelvis
// without a side) and trunk words (spine, chest, back, torso, abdomen, neck, head, jaw, eye,
// nose), with femur/tibia/humerus/radius/... for ASF. A joint whose name matches nothing inherits
// its parent's part; a root that matches nothing is "not body" when a child of it is the pelvis
// (a static file ROOT such as joint_Root above Hips), else the pelvis itself (the ASF "root").
//
// Stateless; every function is thread-safe.
#ifndef MOCAPDB_ENGINE_JOINT_SELECTION_H_
#define MOCAPDB_ENGINE_JOINT_SELECTION_H_

#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// Body part groups. Persistent: stored in archive configurations (PrepareOptionsKey), never
// renumber.
enum class JointGroup : int {
  kAll = 0,        // every joint of the file except End Sites (Bandai: 22 joints, D = 66)
  kFullBody = 1,   // kAll without a static, non-body file ROOT (Bandai: 21 joints, no joint_Root)
  kUpperBody = 2,  // trunk above the pelvis (spine, chest, neck, head) and both arms
  kLowerBody = 3,  // the pelvis and both legs; kUpperBody and kLowerBody partition kFullBody
  kArms = 4,       // both arms from the shoulder (clavicle) to the fingers
  kLegs = 5,       // both legs from the hip to the toes
};

// The group's name as ParseJointGroup accepts it: "all", "full", "upper", "lower", "arms", "legs".
std::string_view JointGroupName(JointGroup group);

// Parses "all", "full", "upper", "lower", "arms", "legs" (case-insensitive; "fullbody",
// "upperbody", "lowerbody", "arm", "leg" also accepted). InvalidArgument naming the input and the
// accepted names otherwise.
Result<JointGroup> ParseJointGroup(std::string_view name);

// What to compare: a group, or explicit joint names, which override the group when non-empty.
struct JointSelection {
  JointGroup group = JointGroup::kAll;
  std::vector<std::string> names;  // exact joint names (End Sites may be named: "Head_End")

  bool operator==(const JointSelection&) const = default;
};

// Joint indices (ascending, no duplicates) of `skeleton` that `selection` picks.
// Explicit names are matched exactly first, then case-insensitively; NotFound "joint selection:
// no joint named 'X' in a skeleton of N joints" for an unknown name. A group that resolves to no
// joint gives NotFound naming the group and the rig's first joints ("no upper joints in rig
// (joint_Root, Hips, ...)"). Cost: O(joints * name length). Thread-safe.
Result<std::vector<int>> ResolveJoints(const Skeleton& skeleton, const JointSelection& selection);

// Index of the body's pelvis: the first joint named like the pelvis (unsided "hip", "hips",
// "pelvis"), else the first joint whose position changes over `positions` (frames x 3*joints),
// else the first joint that is not an End Site, else 0. The Bandai ROOT joint_Root stays at the
// origin: its pelvis is Hips. -1 only for a skeleton without joints. O(joints + frames * joints).
int FindPelvis(const Skeleton& skeleton, const PoseMatrix& positions);

// The left and the right hip joint (the top of each leg that sits away from the pelvis: a leg
// joint with a side whose rest offset is non-zero, e.g. UpperLeg_L / LeftHip, not the zero-offset
// LHipJoint), as {left, right}; -1 where a side has none. Used to find the facing direction.
std::pair<int, int> FindHipPair(const Skeleton& skeleton);

// The left and the right shoulder-level joint (top of each arm with a non-zero offset), as
// {left, right}; -1 where none. The facing direction falls back on these without hips.
std::pair<int, int> FindShoulderPair(const Skeleton& skeleton);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_JOINT_SELECTION_H_
