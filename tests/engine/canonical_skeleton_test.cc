// Tests of engine/canonical_skeleton.h: names, every built-in table on a skeleton of its own
// names, detection on the real rigs of ../shared/data (Bandai Namco, CMU BVH, CMU ASF/AMC with its
// end-of-bone joints checked against the ASF bone lengths), missing joints, user tables.
#include "engine/canonical_skeleton.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <set>
#include <string>

#include "engine/joint_selection.h"
#include "importers/asf_amc_reader.h"
#include "importers/motion_files.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;
using ::testing::HasSubstr;

const std::filesystem::path kData = MOCAPDB_SHARED_DATA;

int Index(CanonicalJoint j) { return static_cast<int>(j); }

// A skeleton whose joints carry `names` (a chain; parents do not matter for mapping).
Skeleton SkeletonOf(const std::vector<std::string>& names) {
  Skeleton s;
  for (size_t i = 0; i < names.size(); ++i) {
    Joint j;
    j.name = names[i];
    j.parent = static_cast<int>(i) - 1;
    s.joints.push_back(j);
  }
  return s;
}

std::vector<std::string> NamesOf(const RigTable& table) {
  return {table.joints.begin(), table.joints.end()};
}

Result<Motion> ReadData(const std::filesystem::path& relative) {
  return ReadMotionFile(kData / relative);
}

TEST(CanonicalSkeletonTest, NamesAreUniqueAndParseBack) {
  std::set<std::string> names;
  for (int k = 0; k < kCanonicalJointCount; ++k) {
    const auto joint = static_cast<CanonicalJoint>(k);
    names.insert(std::string(CanonicalJointName(joint)));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalJoint parsed,
                                 ParseCanonicalJoint(CanonicalJointName(joint)));
    EXPECT_EQ(parsed, joint);
  }
  EXPECT_EQ(names.size(), 19u);
  EXPECT_EQ(CanonicalJointName(CanonicalJoint::kLeftKnee), "left_knee");
  EXPECT_EQ(CanonicalJointName(CanonicalJoint::kRightToe), "right_toe");
  EXPECT_THAT(ParseCanonicalJoint("knee"),
              StatusIs(StatusCode::kInvalidArgument,
                       "canonical skeleton: unknown canonical joint 'knee' (expected pelvis, "
                       "spine, chest"));
}

TEST(CanonicalSkeletonTest, EveryBuiltInTableDetectsItsOwnRig) {
  const std::vector<RigTable>& tables = BuiltInRigTables();
  ASSERT_EQ(tables.size(), 9u);
  for (const RigTable& table : tables) {
    SCOPED_TRACE(table.rig);
    std::vector<std::string> names = NamesOf(table);
    names.insert(names.begin(), "SomeRoot");  // an unmapped joint in front
    const Skeleton skeleton = SkeletonOf(names);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalMapping m, MapToCanonical(skeleton));
    EXPECT_EQ(m.rig, table.rig);
    for (int k = 0; k < kCanonicalJointCount; ++k) EXPECT_EQ(m.joints[k], k + 1);
  }
}

TEST(CanonicalSkeletonTest, TableNamesOfEachRig) {
  std::map<std::string, RigTable> by_rig;
  for (const RigTable& t : BuiltInRigTables()) by_rig[t.rig] = t;
  const int knee = Index(CanonicalJoint::kLeftKnee);
  EXPECT_EQ(by_rig["bandai-namco"].joints[knee], "LowerLeg_L");
  EXPECT_EQ(by_rig["bandai-namco"].joints[Index(CanonicalJoint::kRightShoulder)], "UpperArm_R");
  EXPECT_EQ(by_rig["cmu-bvh"].joints[knee], "LeftKnee");
  EXPECT_EQ(by_rig["cmu-bvh"].joints[Index(CanonicalJoint::kChest)], "Chest2");
  EXPECT_EQ(by_rig["cmu-asf"].joints[knee], "lfemur");  // the knee is the END of the femur
  EXPECT_EQ(by_rig["cmu-asf"].joints[Index(CanonicalJoint::kLeftAnkle)], "ltibia");
  EXPECT_EQ(by_rig["cmu-asf"].joints[Index(CanonicalJoint::kLeftHip)], "lhipjoint");
  EXPECT_EQ(by_rig["cmu-asf"].joints[Index(CanonicalJoint::kRightWrist)], "rradius");
  EXPECT_EQ(by_rig["mixamo"].joints[knee], "mixamorig:LeftLeg");
  EXPECT_EQ(by_rig["humanik"].joints[Index(CanonicalJoint::kLeftToe)], "LeftToeBase");
  EXPECT_EQ(by_rig["humanik"].joints[Index(CanonicalJoint::kChest)], "Spine2");
  EXPECT_EQ(by_rig["kinect"].joints[Index(CanonicalJoint::kPelvis)], "SpineBase");
  EXPECT_EQ(by_rig["kinect"].joints[Index(CanonicalJoint::kRightToe)], "FootRight");
  EXPECT_EQ(by_rig["unreal"].joints[Index(CanonicalJoint::kPelvis)], "pelvis");
  EXPECT_EQ(by_rig["unreal"].joints[Index(CanonicalJoint::kLeftHip)], "thigh_l");
  EXPECT_EQ(by_rig["unreal"].joints[Index(CanonicalJoint::kRightToe)], "ball_r");
  EXPECT_EQ(by_rig["rokoko"].joints[Index(CanonicalJoint::kLeftKnee)], "LeftShin");
  EXPECT_EQ(by_rig["rokoko"].joints[Index(CanonicalJoint::kChest)], "Spine4");
  EXPECT_EQ(by_rig["blender-rigify"].joints[Index(CanonicalJoint::kLeftElbow)], "forearm.L");
  EXPECT_EQ(by_rig["blender-rigify"].joints[Index(CanonicalJoint::kHead)], "spine.006");
}

TEST(CanonicalSkeletonTest, LooseMatchesCaseAndNamespace) {
  // Another Mixamo namespace and lower case: matched loosely, still complete.
  std::vector<std::string> names;
  for (const RigTable& t : BuiltInRigTables()) {
    if (t.rig != "humanik") continue;
    for (const std::string& n : t.joints) names.push_back("mixamorig1:" + n);
  }
  names[0] = "mixamorig1:hips";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalMapping m, MapToCanonical(SkeletonOf(names)));
  EXPECT_EQ(m.joints[0], 0);
  EXPECT_EQ(m.joints[Index(CanonicalJoint::kRightToe)], 18);
  // An exact match beats a loose one: plain HumanIK names pick "humanik", not "mixamo".
  std::vector<std::string> plain;
  for (const RigTable& t : BuiltInRigTables()) {
    if (t.rig == "humanik") plain = NamesOf(t);
  }
  EXPECT_EQ(DetectRig(SkeletonOf(plain)).rig, "humanik");
}

TEST(CanonicalSkeletonTest, EndSitesMatchOnlyExactly) {
  Skeleton s = SkeletonOf({"HIPS"});
  s.joints[0].end_site = true;
  const CanonicalMapping m = DetectRig(s);
  EXPECT_EQ(m.rig, "");
  EXPECT_EQ(m.missing.size(), 19u);
}

TEST(CanonicalSkeletonTest, MissingJointsAreNamed) {
  std::vector<std::string> names;
  for (const RigTable& t : BuiltInRigTables()) {
    if (t.rig == "bandai-namco") names = NamesOf(t);
  }
  names[Index(CanonicalJoint::kLeftToe)] = "ToeBase_L";
  names[Index(CanonicalJoint::kNeck)] = "Nape";
  const Skeleton skeleton = SkeletonOf(names);
  const CanonicalMapping m = DetectRig(skeleton);
  EXPECT_EQ(m.rig, "bandai-namco");
  EXPECT_FALSE(m.complete());
  EXPECT_THAT(m.missing, ::testing::ElementsAre(CanonicalJoint::kNeck, CanonicalJoint::kLeftToe));
  EXPECT_EQ(m.joints[Index(CanonicalJoint::kNeck)], -1);
  EXPECT_THAT(MapToCanonical(skeleton),
              StatusIs(StatusCode::kNotFound,
                       "canonical skeleton: rig 'bandai-namco' maps 17 of 19 canonical joints; "
                       "missing: neck, left_toe"));
  EXPECT_THAT(MapToCanonical(SkeletonOf({"a", "b", "c", "d", "e"})),
              StatusIs(StatusCode::kNotFound,
                       "canonical skeleton: no rig table matches this skeleton (joints a, b, c, d, "
                       "...)"));

  // A user table with the built-in's name fills in the two joints; the rest stays built-in.
  RigTable fix;
  fix.rig = "bandai-namco";
  fix.joints[Index(CanonicalJoint::kLeftToe)] = "ToeBase_L";
  fix.joints[Index(CanonicalJoint::kNeck)] = "Nape";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalMapping fixed, MapToCanonical(skeleton, {fix}));
  EXPECT_EQ(fixed.rig, "bandai-namco");
  EXPECT_EQ(fixed.joints[Index(CanonicalJoint::kLeftToe)], Index(CanonicalJoint::kLeftToe));
  EXPECT_EQ(MergedRigTables({fix}).size(), 9u);
}

TEST(CanonicalSkeletonTest, NewUserTableIsTriedFirst) {
  RigTable mine;
  mine.rig = "studio";
  std::vector<std::string> names;
  for (int k = 0; k < kCanonicalJointCount; ++k) {
    mine.joints[k] = "j" + std::to_string(k);
    names.push_back(mine.joints[k]);
  }
  const std::vector<RigTable> merged = MergedRigTables({mine});
  ASSERT_EQ(merged.size(), 10u);
  EXPECT_EQ(merged[0].rig, "studio");
  EXPECT_THAT(MapToCanonical(SkeletonOf(names)),
              StatusIs(StatusCode::kNotFound, "no rig table matches"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalMapping m, MapToCanonical(SkeletonOf(names), {mine}));
  EXPECT_EQ(m.rig, "studio");
}

TEST(CanonicalSkeletonTest, CanonicalPositionsCopyTheMappedColumns) {
  std::vector<std::string> names;
  for (const RigTable& t : BuiltInRigTables()) {
    if (t.rig == "kinect") names = NamesOf(t);
  }
  // Reverse the joint order, so that canonical k is skeleton joint 18 - k.
  std::reverse(names.begin(), names.end());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalMapping m, MapToCanonical(SkeletonOf(names)));
  PoseMatrix positions(2, 57);
  for (int f = 0; f < 2; ++f) {
    for (int c = 0; c < 57; ++c) positions(f, c) = static_cast<float>(100 * f + c);
  }
  positions(1, 0) = NAN;  // gaps are kept
  const PoseMatrix out = CanonicalPositions(positions, m);
  ASSERT_EQ(out.rows(), 2);
  ASSERT_EQ(out.cols(), 57);
  EXPECT_EQ(out(0, 0), 54.0f);  // pelvis = joint 18, x
  EXPECT_EQ(out(1, 2), 156.0f);
  EXPECT_EQ(out(0, 3 * 18 + 1), 1.0f);  // right_toe = joint 0, y
  EXPECT_TRUE(std::isnan(out(1, 54)));
}

TEST(CanonicalSkeletonTest, CanonicalSkeletonWorksWithJointGroups) {
  const Skeleton& s = CanonicalSkeleton();
  ASSERT_EQ(s.joint_count(), 19);
  EXPECT_EQ(s.joints[0].name, "pelvis");
  EXPECT_EQ(s.joints[Index(CanonicalJoint::kLeftKnee)].parent, Index(CanonicalJoint::kLeftHip));
  EXPECT_EQ(FindHipPair(s),
            std::make_pair(Index(CanonicalJoint::kLeftHip), Index(CanonicalJoint::kRightHip)));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int> arms,
                               ResolveJoints(s, JointSelection{JointGroup::kArms, {}}));
  EXPECT_EQ(arms, (std::vector<int>{5, 6, 7, 8, 9, 10}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int> legs,
                               ResolveJoints(s, JointSelection{JointGroup::kLegs, {}}));
  EXPECT_EQ(legs, (std::vector<int>{11, 12, 13, 14, 15, 16, 17, 18}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int> upper,
                               ResolveJoints(s, JointSelection{JointGroup::kUpperBody, {}}));
  EXPECT_EQ(upper, (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(FindPelvis(s, PoseMatrix::Zero(1, 57)), 0);
}

TEST(CanonicalSkeletonTest, RealRigsAreDetected) {
  MOCAPDB_REQUIRE_SHARED_DATA(kData);
  const std::pair<const char*, const char*> files[] = {
      {"bandai-namco-1/data/dataset-1_walk_normal_001.bvh", "bandai-namco"},
      {"samples/bvh/131_01.bvh", "cmu-bvh"},
      {"samples/asf_amc/02_01.amc", "cmu-asf"}};
  for (const auto& [file, rig] : files) {
    SCOPED_TRACE(file);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, ReadData(file));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalMapping m, MapToCanonical(motion.skeleton));
    EXPECT_EQ(m.rig, rig);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion canonical, ToCanonicalMotion(motion));
    EXPECT_EQ(canonical.positions.rows(), motion.frame_count);
    EXPECT_EQ(canonical.positions.cols(), 57);
    // Up is Y in all three: the head is above the pelvis, the pelvis above the ankles.
    const auto y = [&](CanonicalJoint j) { return canonical.positions(0, 3 * Index(j) + 1); };
    EXPECT_GT(y(CanonicalJoint::kHead), y(CanonicalJoint::kNeck));
    EXPECT_GT(y(CanonicalJoint::kNeck), y(CanonicalJoint::kChest));
    EXPECT_GT(y(CanonicalJoint::kChest), y(CanonicalJoint::kPelvis));
    EXPECT_GT(y(CanonicalJoint::kPelvis), y(CanonicalJoint::kLeftKnee));
    EXPECT_GT(y(CanonicalJoint::kLeftKnee), y(CanonicalJoint::kLeftAnkle));
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion bandai,
                               ReadData("bandai-namco-1/data/dataset-1_walk_normal_001.bvh"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(CanonicalMapping m, MapToCanonical(bandai.skeleton));
  EXPECT_EQ(bandai.skeleton.joints[m.joints[0]].name, "Hips");
  EXPECT_EQ(bandai.skeleton.joints[m.joints[Index(CanonicalJoint::kLeftWrist)]].name, "Hand_L");
}

// The ASF reader puts each joint at the END of its bone: the canonical distances between
// neighbouring limb joints must equal the lengths of the bones between them.
TEST(CanonicalSkeletonTest, AsfLimbSegmentsAreTheBoneLengths) {
  MOCAPDB_REQUIRE_SHARED_DATA(kData);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::string asf_text,
                               ReadFileBytes(kData / "samples/asf_amc/02.asf"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(AsfSkeleton asf, ParseAsf(asf_text, "02.asf"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion motion, ReadData("samples/asf_amc/02_01.amc"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion c, ToCanonicalMotion(motion));
  const auto distance = [&](int frame, CanonicalJoint a, CanonicalJoint b) {
    return (c.positions.block(frame, 3 * Index(a), 1, 3) -
            c.positions.block(frame, 3 * Index(b), 1, 3))
        .norm();
  };
  const auto bone = [&](const char* name) {
    return asf.bones[asf.FindBone(name)].length * asf.metres_per_unit();
  };
  // Hand-checked: ltibia 7.28717 units of 0.0254 / 0.45 m = 0.41132 m (knee to ankle).
  EXPECT_NEAR(bone("ltibia"), 0.41132, 1e-5);
  struct Segment {
    CanonicalJoint from, to;
    const char* bone;
  };
  const Segment segments[] = {
      {CanonicalJoint::kLeftHip, CanonicalJoint::kLeftKnee, "lfemur"},
      {CanonicalJoint::kLeftKnee, CanonicalJoint::kLeftAnkle, "ltibia"},
      {CanonicalJoint::kLeftAnkle, CanonicalJoint::kLeftToe, "lfoot"},
      {CanonicalJoint::kRightKnee, CanonicalJoint::kRightAnkle, "rtibia"},
      {CanonicalJoint::kLeftShoulder, CanonicalJoint::kLeftElbow, "lhumerus"},
      {CanonicalJoint::kLeftElbow, CanonicalJoint::kLeftWrist, "lradius"},
      {CanonicalJoint::kRightElbow, CanonicalJoint::kRightWrist, "rradius"},
      {CanonicalJoint::kNeck, CanonicalJoint::kHead, "upperneck"}};
  for (const Segment& s : segments) {
    SCOPED_TRACE(s.bone);
    for (int frame : {0, motion.frame_count / 2, motion.frame_count - 1}) {
      EXPECT_NEAR(distance(frame, s.from, s.to), bone(s.bone), 1e-4);
    }
  }
}

TEST(CanonicalSkeletonTest, ToCanonicalMotionErrors) {
  Motion m;
  m.name = "odd";
  m.skeleton = SkeletonOf({"a"});
  m.positions = PoseMatrix::Zero(1, 4);
  EXPECT_THAT(ToCanonicalMotion(m),
              StatusIs(StatusCode::kInvalidArgument,
                       "odd: canonical skeleton: positions have 4 columns for 1 joints"));
  m.positions = PoseMatrix::Zero(1, 3);
  EXPECT_THAT(ToCanonicalMotion(m), StatusIs(StatusCode::kNotFound, "odd: canonical skeleton"));
}

}  // namespace
}  // namespace mocapdb::engine
