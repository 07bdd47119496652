// Tests for engine/joint_selection.h: groups on the real Bandai Namco and CMU rigs, name rules on
// small hand-made rigs (Mixamo prefix, side spellings), explicit names, errors, the pelvis.
#include "engine/joint_selection.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "importers/bvh_reader.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;
using ::testing::ElementsAre;
using ::testing::ElementsAreArray;

const std::string kData = MOCAPDB_SHARED_DATA;

// Reads and parses a BVH file of the shared data; the test is skipped when the file is absent
// (failed under CI: MOCAPDB_REQUIRE_SHARED_DATA).
#define LOAD_BVH_OR_SKIP(motion, relative)                    \
  const std::string path_##motion = kData + "/" + (relative); \
  MOCAPDB_REQUIRE_SHARED_DATA(path_##motion);                 \
  std::ifstream in_##motion(path_##motion, std::ios::binary); \
  std::stringstream text_##motion;                            \
  text_##motion << in_##motion.rdbuf();                       \
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, ParseBvh(text_##motion.str(), path_##motion))

std::vector<std::string> Names(const Skeleton& skeleton, const std::vector<int>& joints) {
  std::vector<std::string> out;
  for (int j : joints) out.push_back(skeleton.joints[j].name);
  return out;
}

std::vector<std::string> GroupNames(const Skeleton& skeleton, JointGroup group) {
  Result<std::vector<int>> r = ResolveJoints(skeleton, JointSelection{group, {}});
  EXPECT_THAT(r, IsOk());
  return r.ok() ? Names(skeleton, *r) : std::vector<std::string>{};
}

// A skeleton from (name, parent) pairs; every joint gets a non-zero offset unless `zero` says.
Skeleton MakeSkeleton(const std::vector<std::pair<std::string, int>>& joints,
                      const std::vector<std::string>& zero_offset = {}) {
  Skeleton s;
  for (const auto& [name, parent] : joints) {
    Joint j;
    j.name = name;
    j.parent = parent;
    j.offset = {1, 0, 0};
    for (const std::string& z : zero_offset) {
      if (z == name) j.offset = {0, 0, 0};
    }
    s.joints.push_back(j);
  }
  return s;
}

TEST(JointSelectionTest, BandaiGroups) {
  LOAD_BVH_OR_SKIP(motion, "bandai-namco-1/data/dataset-1_walk_normal_001.bvh");
  const Skeleton& s = motion.skeleton;
  EXPECT_EQ(GroupNames(s, JointGroup::kAll).size(), 22u);
  EXPECT_EQ(GroupNames(s, JointGroup::kAll).front(), "joint_Root");
  const std::vector<std::string> full = GroupNames(s, JointGroup::kFullBody);
  EXPECT_EQ(full.size(), 21u);
  EXPECT_EQ(full.front(), "Hips");
  EXPECT_THAT(
      GroupNames(s, JointGroup::kUpperBody),
      ElementsAre("Spine", "Chest", "Neck", "Head", "Shoulder_L", "UpperArm_L", "LowerArm_L",
                  "Hand_L", "Shoulder_R", "UpperArm_R", "LowerArm_R", "Hand_R"));
  EXPECT_THAT(GroupNames(s, JointGroup::kLowerBody),
              ElementsAre("Hips", "UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", "UpperLeg_R",
                          "LowerLeg_R", "Foot_R", "Toes_R"));
  EXPECT_THAT(GroupNames(s, JointGroup::kArms),
              ElementsAre("Shoulder_L", "UpperArm_L", "LowerArm_L", "Hand_L", "Shoulder_R",
                          "UpperArm_R", "LowerArm_R", "Hand_R"));
  EXPECT_THAT(GroupNames(s, JointGroup::kLegs),
              ElementsAre("UpperLeg_L", "LowerLeg_L", "Foot_L", "Toes_L", "UpperLeg_R",
                          "LowerLeg_R", "Foot_R", "Toes_R"));
  EXPECT_EQ(s.joints[FindPelvis(s, motion.positions)].name, "Hips");
  const auto [left, right] = FindHipPair(s);
  ASSERT_GE(left, 0);
  ASSERT_GE(right, 0);
  EXPECT_EQ(s.joints[left].name, "UpperLeg_L");
  EXPECT_EQ(s.joints[right].name, "UpperLeg_R");
  const auto [ls, rs] = FindShoulderPair(s);
  EXPECT_EQ(s.joints[ls].name, "Shoulder_L");
  EXPECT_EQ(s.joints[rs].name, "Shoulder_R");
}

TEST(JointSelectionTest, CmuGroups) {
  LOAD_BVH_OR_SKIP(motion, "samples/bvh/131_01.bvh");
  const Skeleton& s = motion.skeleton;
  EXPECT_EQ(GroupNames(s, JointGroup::kAll).size(), 31u);
  EXPECT_EQ(GroupNames(s, JointGroup::kFullBody).size(), 31u);  // the ROOT is Hips: body
  EXPECT_THAT(GroupNames(s, JointGroup::kLowerBody),
              ElementsAre("Hips", "LHipJoint", "LeftHip", "LeftKnee", "LeftAnkle", "LeftToe",
                          "RHipJoint", "RightHip", "RightKnee", "RightAnkle", "RightToe"));
  EXPECT_THAT(GroupNames(s, JointGroup::kUpperBody),
              ElementsAre("lowerback", "Chest", "Chest2", "lowerneck", "Neck", "Head", "LeftCollar",
                          "LeftShoulder", "LeftElbow", "LeftWrist", "lhand", "LFingers", "LThumb",
                          "RightCollar", "RightShoulder", "RightElbow", "RightWrist", "rhand",
                          "RFingers", "RThumb"));
  EXPECT_EQ(GroupNames(s, JointGroup::kArms).size(), 14u);
  EXPECT_EQ(GroupNames(s, JointGroup::kLegs).size(), 10u);
  EXPECT_EQ(s.joints[FindPelvis(s, motion.positions)].name, "Hips");
  const auto [left, right] = FindHipPair(s);  // LHipJoint has a zero offset: skipped
  EXPECT_EQ(s.joints[left].name, "LeftHip");
  EXPECT_EQ(s.joints[right].name, "RightHip");
}

TEST(JointSelectionTest, MixamoPrefixAndSideSpellings) {
  const Skeleton s = MakeSkeleton({{"mixamorig:Hips", -1},
                                   {"mixamorig:Spine", 0},
                                   {"mixamorig:LeftArm", 1},
                                   {"mixamorig:RightForeArm", 1},
                                   {"L_Hand", 1},
                                   {"hand.R", 1},
                                   {"mixamorig:LeftUpLeg", 0},
                                   {"Knee_Left", 6},
                                   {"mixamorig:LeftEye", 1},
                                   {"Prop", 0}});
  EXPECT_THAT(GroupNames(s, JointGroup::kArms),
              ElementsAre("mixamorig:LeftArm", "mixamorig:RightForeArm", "L_Hand", "hand.R"));
  EXPECT_THAT(GroupNames(s, JointGroup::kLegs), ElementsAre("mixamorig:LeftUpLeg", "Knee_Left"));
  // The eye counts as trunk; "Prop" (no part word) inherits from the pelvis: trunk.
  EXPECT_THAT(GroupNames(s, JointGroup::kUpperBody),
              ElementsAre("mixamorig:Spine", "mixamorig:LeftArm", "mixamorig:RightForeArm",
                          "L_Hand", "hand.R", "mixamorig:LeftEye", "Prop"));
  EXPECT_THAT(GroupNames(s, JointGroup::kLowerBody),
              ElementsAre("mixamorig:Hips", "mixamorig:LeftUpLeg", "Knee_Left"));
  const auto [left, right] = FindShoulderPair(s);
  EXPECT_EQ(s.joints[left].name, "mixamorig:LeftArm");
  EXPECT_EQ(s.joints[right].name, "mixamorig:RightForeArm");
}

TEST(JointSelectionTest, StaticRootIsNotBodyButAsfRootIsThePelvis) {
  Skeleton bandai_like = MakeSkeleton({{"joint_Root", -1}, {"Hips", 0}, {"Spine", 1}});
  bandai_like.joints.push_back(Joint{"Spine_End", 2, {0, 1, 0}, {}, true});
  EXPECT_THAT(GroupNames(bandai_like, JointGroup::kAll),
              ElementsAre("joint_Root", "Hips", "Spine"));
  EXPECT_THAT(GroupNames(bandai_like, JointGroup::kFullBody), ElementsAre("Hips", "Spine"));
  const Skeleton asf_like = MakeSkeleton(
      {{"root", -1}, {"lhipjoint", 0}, {"lfemur", 1}, {"lowerback", 0}, {"lhumerus", 3}});
  EXPECT_THAT(GroupNames(asf_like, JointGroup::kFullBody),
              ElementsAre("root", "lhipjoint", "lfemur", "lowerback", "lhumerus"));
  EXPECT_THAT(GroupNames(asf_like, JointGroup::kLowerBody),
              ElementsAre("root", "lhipjoint", "lfemur"));
  EXPECT_THAT(GroupNames(asf_like, JointGroup::kArms), ElementsAre("lhumerus"));
}

TEST(JointSelectionTest, ExplicitNamesAscendingUniqueCaseInsensitiveAndEndSites) {
  Skeleton s = MakeSkeleton({{"Hips", -1}, {"Spine", 0}, {"Head", 1}});
  s.joints.push_back(Joint{"Head_End", 2, {0, 1, 0}, {}, true});
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      std::vector<int> joints,
      ResolveJoints(s, JointSelection{JointGroup::kArms, {"Head_End", "hips", "Head", "Hips"}}));
  EXPECT_THAT(joints, ElementsAre(0, 2, 3));
}

TEST(JointSelectionTest, Errors) {
  const Skeleton s = MakeSkeleton({{"Hips", -1}, {"Spine", 0}, {"Head", 1}});
  EXPECT_THAT(ResolveJoints(s, JointSelection{JointGroup::kAll, {"Head", "Tail"}}),
              StatusIs(StatusCode::kNotFound,
                       "joint selection: no joint named 'Tail' in a skeleton of 3 joints"));
  EXPECT_THAT(
      ResolveJoints(s, JointSelection{JointGroup::kArms, {}}),
      StatusIs(StatusCode::kNotFound, "no arms joints in rig (Hips, Spine, Head; 3 joints)"));
  EXPECT_THAT(ParseJointGroup("torso"),
              StatusIs(StatusCode::kInvalidArgument, "unknown group 'torso'"));
}

TEST(JointSelectionTest, ParseJointGroupNames) {
  const std::vector<std::pair<std::string, JointGroup>> cases = {
      {"all", JointGroup::kAll},         {"full", JointGroup::kFullBody},
      {"Upper", JointGroup::kUpperBody}, {"lower", JointGroup::kLowerBody},
      {"arms", JointGroup::kArms},       {"LEGS", JointGroup::kLegs}};
  for (const auto& [name, group] : cases) {
    Result<JointGroup> r = ParseJointGroup(name);
    ASSERT_THAT(r, IsOk());
    EXPECT_EQ(*r, group) << name;
    EXPECT_EQ(*ParseJointGroup(JointGroupName(group)), group);
  }
}

TEST(JointSelectionTest, PelvisFallsBackOnTheFirstMovingJoint) {
  const Skeleton s = MakeSkeleton({{"Base", -1}, {"Body", 0}, {"Tip", 1}});
  PoseMatrix positions = PoseMatrix::Zero(3, 9);
  positions(2, 3 + 1) = 0.5f;          // Body moves in frame 2
  positions.col(6).setConstant(2.0f);  // Tip is offset but still
  EXPECT_EQ(FindPelvis(s, positions), 1);
  EXPECT_EQ(FindPelvis(s, PoseMatrix::Zero(3, 9)), 0);  // nothing moves: the first joint
  EXPECT_EQ(FindPelvis(Skeleton{}, PoseMatrix()), -1);
  const Skeleton named = MakeSkeleton({{"joint_Root", -1}, {"Pelvis", 0}});
  EXPECT_EQ(FindPelvis(named, PoseMatrix::Zero(2, 6)), 1);
}

}  // namespace
}  // namespace mocapdb::engine
