// File: engine/canonical_skeleton.h
//
// One archive, many rigs (issue 6): a canonical skeleton of 19 body joints (pelvis, spine, chest,
// neck, head, and left/right shoulder, elbow, wrist, hip, knee, ankle, toe) and name mapping
// tables from the rigs in use to it, so that motions of different rigs compare on the same joints.
// CanonicalPositions picks the mapped joints' world positions (frames x 57) and CanonicalSkeleton
// gives the skeleton those columns belong to (joint names = the canonical names, so joint
// selections by group or by name work on it).
//
// Which point of the body each canonical joint is (the rule every table follows):
//   pelvis   the hip centre that carries the trajectory     spine  the first spine joint above it
//   chest    the joint the clavicles (and neck) hang from   neck   the lower neck
//   head     the top of the neck (base of the skull)        shoulder  the top of the upper arm
//   elbow, wrist, knee, ankle: the joint itself             hip    the top of the thigh
//   toe      the ball of the foot (toe base), not the tip
//
// Built-in tables (BuiltInRigTables(), in detection order):
//   bandai-namco  Hips Spine Chest Neck Head UpperArm_L LowerArm_L Hand_L UpperLeg_L LowerLeg_L
//                 Foot_L Toes_L (and _R). Shoulder_L is the clavicle: not the shoulder.
//   cmu-bvh       Hips Chest Chest2 Neck Head LeftShoulder LeftElbow LeftWrist LeftHip LeftKnee
//                 LeftAnkle LeftToe (and Right...): the cgspeed conversion of CMU, which has no
//                 thorax bone (lowerneck sits on Chest2), so chest = Chest2.
//   cmu-asf       root lowerback thorax lowerneck upperneck lclavicle lhumerus lradius lhipjoint
//                 lfemur ltibia lfoot (and r...). The ASF/AMC reader puts each bone's joint at the
//                 END of the bone (importers/asf_amc_reader.h), so a canonical joint is the bone
//                 that ENDS there: the knee is the end of lfemur ("lfemur"), the ankle the end of
//                 ltibia, the toe base the end of lfoot, the hip the end of lhipjoint, the
//                 shoulder the end of lclavicle, the elbow the end of lhumerus, the wrist the end
//                 of lradius; neck = end of lowerneck and head = end of upperneck (as the CMU BVH's
//                 Neck and Head), chest = end of thorax (where the clavicles start).
//   mixamo        mixamorig:Hips Spine Spine2 Neck Head LeftArm LeftForeArm LeftHand LeftUpLeg
//                 LeftLeg LeftFoot LeftToeBase (each behind "mixamorig:").
//   humanik       the same names without a prefix (MotionBuilder HumanIK).
//   kinect        SpineBase SpineMid SpineShoulder Neck Head ShoulderLeft ElbowLeft WristLeft
//                 HipLeft KneeLeft AnkleLeft FootLeft (and ...Right).
//   unreal        the UE4 mannequin: pelvis spine_01 spine_03 neck_01 head upperarm_l lowerarm_l
//                 hand_l thigh_l calf_l foot_l ball_l (and _r); the clavicles hang from spine_03.
//   rokoko        Rokoko's Newton skeleton: Hips Spine1 Spine4 Neck Head LeftArm LeftForeArm
//                 LeftHand LeftThigh LeftShin LeftFoot LeftToe (and Right...).
//   blender-rigify  Blender's metarig, .L/.R suffixes: spine (its head is the hips) spine.001
//                 spine.003 spine.004 spine.006 upper_arm.L forearm.L hand.L thigh.L shin.L
//                 foot.L toe.L (and .R).
// The last three were added for FBX and glTF files (issue 19); Mixamo's FBX names are "mixamo"
// (the namespace rule below also takes "mixamorig1:" and Blender's "Armature|" paths).
//
// A user table (ParseRigTable's JSON shape, read by the CLI) with the name of a built-in one
// overrides that table's entries; a new name adds a table, tried before the built-in ones.
//
// Stateless; every function is thread-safe.
#ifndef MOCAPDB_ENGINE_CANONICAL_SKELETON_H_
#define MOCAPDB_ENGINE_CANONICAL_SKELETON_H_

#include <array>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::engine {

// The canonical joints, in column order of CanonicalPositions. Persistent (stored by name in
// preparation keys through RigTable): never renumber.
enum class CanonicalJoint : int {
  kPelvis = 0,
  kSpine,
  kChest,
  kNeck,
  kHead,
  kLeftShoulder,
  kLeftElbow,
  kLeftWrist,
  kRightShoulder,
  kRightElbow,
  kRightWrist,
  kLeftHip,
  kLeftKnee,
  kLeftAnkle,
  kLeftToe,
  kRightHip,
  kRightKnee,
  kRightAnkle,
  kRightToe,
};
inline constexpr int kCanonicalJointCount = 19;

// "pelvis", "spine", "chest", "neck", "head", "left_shoulder", ..., "right_toe" (the joint names
// of CanonicalSkeleton()). REQUIRES 0 <= joint < kCanonicalJointCount.
std::string_view CanonicalJointName(CanonicalJoint joint);

// The canonical joint of an exact canonical name; InvalidArgument "canonical skeleton: unknown
// canonical joint 'X' (expected pelvis, spine, ...)" otherwise.
Result<CanonicalJoint> ParseCanonicalJoint(std::string_view name);

// How one rig names the canonical joints.
struct RigTable {
  std::string rig;  // e.g. "bandai-namco"; user tables with a built-in's name override it
  // The rig's joint name for each canonical joint, indexed by CanonicalJoint; "" = the rig has
  // no such joint (a user table: keep the built-in's entry).
  std::array<std::string, kCanonicalJointCount> joints;

  bool operator==(const RigTable&) const = default;
};

// The built-in tables (see the file comment), in detection order. Built once; thread-safe.
const std::vector<RigTable>& BuiltInRigTables();

// The tables detection tries: `extra` tables whose rig is new, in their order, then the built-in
// ones, where an `extra` table with a built-in's rig name replaces that table's non-empty
// entries. Cost: O(tables).
std::vector<RigTable> MergedRigTables(const std::vector<RigTable>& extra);

// Which joint of a skeleton each canonical joint is.
struct CanonicalMapping {
  std::string rig;  // the table that mapped most joints ("" when none maps any)
  // Skeleton joint index per canonical joint, -1 where the table has none or the skeleton lacks it.
  std::array<int, kCanonicalJointCount> joints;
  std::vector<CanonicalJoint> missing;  // the unmapped canonical joints, in enum order

  // All canonical joints are mapped: the rig takes part in cross-rig (canonical) comparison.
  bool complete() const { return missing.empty(); }
};

// The table (of MergedRigTables(extra)) that maps most canonical joints of `skeleton`, with the
// joints it maps. A table's name matches a joint exactly, else case-insensitively, else by the
// part after a namespace prefix (up to the last ':' or '|', "mixamorig1:Hips" ~ "Hips"); End
// Sites match only exactly. Ties go to the table with more exact matches, then to the earlier
// table. Never fails: a rig no table fits gives rig "" and every joint missing.
// Cost: O(tables * 19 * joints * name length). Thread-safe.
CanonicalMapping DetectRig(const Skeleton& skeleton, const std::vector<RigTable>& extra = {});

// DetectRig when its mapping is complete. NotFound "canonical skeleton: rig 'cmu-bvh' maps 17 of
// 19 canonical joints; missing: left_toe, right_toe" (or "no rig table matches this skeleton
// (joints Hips, Spine, ...)") otherwise. Cost as DetectRig. Thread-safe.
Result<CanonicalMapping> MapToCanonical(const Skeleton& skeleton,
                                        const std::vector<RigTable>& extra = {});

// The canonical skeleton: 19 joints named by CanonicalJointName, parents pelvis <- spine <- chest
// <- neck <- head, chest <- shoulders <- elbows <- wrists, pelvis <- hips <- knees <- ankles <-
// toes; nominal rest offsets of an adult in metres (Y up, facing +Z, left at +X; the engine uses
// them only to see that the hips and shoulders sit apart), no channels. Built once; thread-safe.
const Skeleton& CanonicalSkeleton();

// The canonical joints' positions: frames x 57, column 3k + a = coordinate a of canonical joint
// k, copied from `positions` (frames x 3 * skeleton joints of the mapped skeleton; NaN gaps are
// kept). REQUIRES a complete mapping whose indices are columns of `positions` (asserted).
// Cost: O(frames * 57).
PoseMatrix CanonicalPositions(const PoseMatrix& positions, const CanonicalMapping& mapping);

// `motion` on the canonical skeleton: same name, source, format, labels, frame rate and frame
// count; skeleton = CanonicalSkeleton(), positions = CanonicalPositions, no channels (the
// canonical skeleton has none). Errors as MapToCanonical, and InvalidArgument for positions
// whose columns are not 3 per joint, with the motion's name as context.
Result<Motion> ToCanonicalMotion(const Motion& motion, const std::vector<RigTable>& extra = {});

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_CANONICAL_SKELETON_H_
