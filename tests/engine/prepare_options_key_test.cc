// Tests for engine/prepare_options_key.h: the canonical text of every key version (1 to 5), the
// round trip through ParsePrepareOptionsKey, old keys reading as the configuration they meant,
// and the parse errors with their text.
#include "engine/prepare_options_key.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "engine/prepare.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;

// The default of key versions 2 and 3: the current default with its half of the frames kept by
// rule 1's ranking (KeypointSpacing::kDeviation), whose key is written as version 2 or 3.
PrepareOptions Version3Default() {
  PrepareOptions o;
  o.keypoints.spacing = KeypointSpacing::kDeviation;
  return o;
}

TEST(PrepareOptionsKeyTest, IsCanonicalText) {
  EXPECT_EQ(PrepareOptionsKey(PrepareOptions{}),
            "version=4;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=0;gaps=0;rig_tables=;keypoint_spacing=2;clip_heading=0;speed_weight=0;"
            "hands_weight=0;relation_weight=0");
  EXPECT_EQ(PrepareOptionsKey(Version3Default()),
            "version=2;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1");
  EXPECT_EQ(PrepareOptionsKey(PositionsPreset()),
            "version=2;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=1;center=0;velocity_weight=0;trajectory_weight=0");
  EXPECT_EQ(PrepareOptionsKey(PaperPreset()),
            "version=2;joints=all;names=;root_relative=0;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0;literal_rule2=0;"
            "feature=7;width=0;arm_weight=1;center=0;velocity_weight=0;trajectory_weight=0");
  PrepareOptions a;
  PrepareOptions b;
  EXPECT_EQ(PrepareOptionsKey(a), PrepareOptionsKey(b));
  b.keypoints.epsilon = 0.2;
  EXPECT_NE(PrepareOptionsKey(a), PrepareOptionsKey(b));
}

TEST(PrepareOptionsKeyTest, RoundTrips) {
  PrepareOptions o;
  o.joints.group = JointGroup::kLegs;
  o.joints.names = {"Head", "a,b;c=d%e", ""};
  o.normalize.face_forward = true;
  o.normalize.body_scale = true;
  o.normalize.resample_hz = 29.97;
  o.normalize.up_axis = 2;
  o.keypoints.delta = 1.0 / 3.0;
  o.keypoints.epsilon = 1e-7;
  o.keypoints.keep_fraction = 0.123456789012345;
  o.keypoints.literal_rule2 = true;
  o.feature = FeatureKind::kBoth;
  o.width = 3;
  o.arm_weight = 2.5;
  o.center = CenterMode::kFirstFrame;
  o.velocity_weight = 0.1;
  o.trajectory_weight = 1.0 / 3.0;
  for (const PrepareOptions& options : {PrepareOptions{}, PaperPreset(), PositionsPreset(), o}) {
    const std::string key = PrepareOptionsKey(options);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(key));
    EXPECT_EQ(back, options) << key;
    EXPECT_EQ(PrepareOptionsKey(back), key);
  }
  EXPECT_NE(PrepareOptionsKey(o).find("names=Head,a%2Cb%3Bc%3Dd%25e,;"), std::string::npos);
}

TEST(PrepareOptionsKeyTest, Errors) {
  const std::string good = PrepareOptionsKey(Version3Default());
  const auto with = [&good](const std::string& from, const std::string& to) {
    std::string k = good;
    k.replace(k.find(from), from.size(), to);
    return k;
  };
  EXPECT_THAT(ParsePrepareOptionsKey(with(";width=0", "")),
              StatusIs(StatusCode::kInvalidArgument, "prepare options key: missing field 'width'"));
  EXPECT_THAT(ParsePrepareOptionsKey(good + ";width=1"),
              StatusIs(StatusCode::kInvalidArgument, "repeated field 'width'"));
  EXPECT_THAT(ParsePrepareOptionsKey(good + ";speed=2"),
              StatusIs(StatusCode::kInvalidArgument, "unknown field 'speed'"));
  EXPECT_THAT(
      ParsePrepareOptionsKey(with("version=2", "version=6")),
      StatusIs(StatusCode::kInvalidArgument, "unsupported version 6 (this build reads 1 to 5)"));
  // A version 2 key relabelled 3 lacks the version 3 fields.
  EXPECT_THAT(ParsePrepareOptionsKey(with("version=2", "version=3")),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'canonical'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with(";trajectory_weight=1", "")),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'trajectory_weight'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("center=0", "center=3")),
              StatusIs(StatusCode::kInvalidArgument, "bad value '3' for field 'center'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("arm_weight=2", "arm_weight=-2")),
              StatusIs(StatusCode::kInvalidArgument, "arm_weight must be finite and >= 0"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("delta=1", "delta=x")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'x' for field 'delta'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("feature=7", "feature=positions")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'positions' for field 'feature'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("root_relative=1", "root_relative=yes")),
              StatusIs(StatusCode::kInvalidArgument, "field 'root_relative'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("width=0", "width=-1")),
              StatusIs(StatusCode::kInvalidArgument, "width must be in 0..1000, not -1"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("names=", "names=%4")),
              StatusIs(StatusCode::kInvalidArgument, "bad escape"));
  EXPECT_THAT(ParsePrepareOptionsKey(""),
              StatusIs(StatusCode::kInvalidArgument, "expected field=value"));
}

// Keys written before the pose row extensions still read, as the configuration they meant.
TEST(PrepareOptionsKeyTest, Version1KeysStillParse) {
  const std::string v1_default =
      "version=1;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
      "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
      "feature=7;width=0";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(v1_default));
  EXPECT_EQ(back, PositionsPreset());
  const std::string v1_paper =
      "version=1;joints=all;names=;root_relative=0;face_forward=0;body_scale=0;"
      "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0;literal_rule2=0;"
      "feature=7;width=0";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(v1_paper));
  EXPECT_EQ(back, PaperPreset());
  // A version 1 key does not know the new fields.
  EXPECT_THAT(ParsePrepareOptionsKey(v1_default + ";arm_weight=1"),
              StatusIs(StatusCode::kInvalidArgument, "unknown field 'arm_weight'"));
}

// Options whose new fields have their defaults keep the version 2 text byte for byte, so the
// configuration keys of existing archives do not change.
TEST(PrepareOptionsKeyTest, Version3DefaultsKeepTheVersion2Text) {
  const PrepareOptions d = Version3Default();
  EXPECT_FALSE(d.canonical);
  EXPECT_EQ(d.gaps, GapFill::kInterpolate);
  EXPECT_TRUE(d.rig_tables.empty());
  const std::string v2 =
      "version=2;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;resample_hz=0;"
      "up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;feature=7;width=0;"
      "arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1";
  EXPECT_EQ(PrepareOptionsKey(d), v2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions parsed, ParsePrepareOptionsKey(v2));
  EXPECT_EQ(parsed, d);
  EXPECT_EQ(PrepareOptionsKey(parsed), v2);
}

TEST(PrepareOptionsKeyTest, Version3TextAndRoundTrip) {
  PrepareOptions o = Version3Default();
  o.canonical = true;
  o.normalize.resample_hz = 30;
  o.normalize.body_scale = true;
  EXPECT_EQ(PrepareOptionsKey(o),
            "version=3;joints=all;names=;root_relative=1;face_forward=0;body_scale=1;"
            "resample_hz=30;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=1;gaps=0;rig_tables=");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(PrepareOptionsKey(o)));
  EXPECT_EQ(back, o);

  PrepareOptions r = Version3Default();
  r.gaps = GapFill::kReject;
  EXPECT_THAT(PrepareOptionsKey(r), ::testing::EndsWith(";canonical=0;gaps=1;rig_tables="));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(PrepareOptionsKey(r)));
  EXPECT_EQ(back, r);

  // Rig tables with every separator in their names survive the key.
  PrepareOptions t = Version3Default();
  t.canonical = true;
  RigTable a;
  a.rig = "studio:a|b";
  a.joints[static_cast<int>(CanonicalJoint::kPelvis)] = "ns:Hips";
  a.joints[static_cast<int>(CanonicalJoint::kLeftToe)] = "toe+1,=;%";
  RigTable b;
  b.rig = "empty";
  t.rig_tables = {a, b};
  const std::string key = PrepareOptionsKey(t);
  EXPECT_THAT(key, ::testing::EndsWith(
                       ";rig_tables=studio%3Aa%7Cb:pelvis+ns%3AHips+left_toe+toe%2B1%2C%3D%3B%25,"
                       "empty:"));
  EXPECT_EQ(key.find('|'), std::string::npos);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(key));
  EXPECT_EQ(back, t);
}

TEST(PrepareOptionsKeyTest, Version3Errors) {
  PrepareOptions o = Version3Default();
  o.canonical = true;
  const std::string good = PrepareOptionsKey(o);
  const auto with = [&good](const std::string& from, const std::string& to) {
    std::string k = good;
    k.replace(k.find(from), from.size(), to);
    return k;
  };
  EXPECT_THAT(ParsePrepareOptionsKey(with(";gaps=0", "")),
              StatusIs(StatusCode::kInvalidArgument, "prepare options key: missing field 'gaps'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("gaps=0", "gaps=2")),
              StatusIs(StatusCode::kInvalidArgument, "bad value '2' for field 'gaps'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("canonical=1", "canonical=yes")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'yes' for field 'canonical'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("rig_tables=", "rig_tables=x")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'x' for field 'rig_tables'"));
  EXPECT_THAT(
      ParsePrepareOptionsKey(with("rig_tables=", "rig_tables=x:pelvis")),
      StatusIs(StatusCode::kInvalidArgument, "bad value 'x:pelvis' for field 'rig_tables'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("rig_tables=", "rig_tables=x:knee+K")),
              StatusIs(StatusCode::kInvalidArgument, "bad value 'knee' for field 'rig_tables'"));
  PrepareOptions bad;
  bad.gaps = static_cast<GapFill>(7);
  EXPECT_THAT(ValidatePrepareOptions(bad),
              StatusIs(StatusCode::kInvalidArgument, "prepare: unknown gap policy 7"));
}

// Body-frame fields (key version 4): the text and the round trip.
TEST(PrepareOptionsKeyTest, Version4TextAndRoundTrip) {
  PrepareOptions o = Version3Default();
  o.speed_weight = 0.5;
  EXPECT_EQ(PrepareOptionsKey(o),
            "version=4;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=0;gaps=0;rig_tables=;keypoint_spacing=0;clip_heading=0;"
            "speed_weight=0.5;hands_weight=0;relation_weight=0");
  PrepareOptions all = o;
  all.clip_heading = true;
  all.hands_weight = 1.0 / 3.0;
  all.relation_weight = 2;
  all.canonical = true;
  for (const PrepareOptions& options : {o, all}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back,
                                 ParsePrepareOptionsKey(PrepareOptionsKey(options)));
    EXPECT_EQ(back, options);
  }
  // Older keys get the off values; a version 3 key relabelled 4 lacks the new fields.
  PrepareOptions v3 = Version3Default();
  v3.canonical = true;
  const std::string v3_key = PrepareOptionsKey(v3);
  EXPECT_EQ(v3_key.rfind("version=3;", 0), 0u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(v3_key));
  EXPECT_EQ(back, v3);
  EXPECT_FALSE(back.clip_heading);
  EXPECT_EQ(back.keypoints.spacing, KeypointSpacing::kDeviation);
  EXPECT_EQ(back.speed_weight, 0);
  std::string relabelled = v3_key;
  relabelled.replace(0, 9, "version=4");
  EXPECT_THAT(ParsePrepareOptionsKey(relabelled),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'keypoint_spacing'"));
  // The default's spacing: in the key, and only 0 or 1.
  std::string even = PrepareOptionsKey(PrepareOptions{});
  MOCAPDB_ASSERT_OK_AND_ASSIGN(back, ParsePrepareOptionsKey(even));
  EXPECT_EQ(back, PrepareOptions{});
  even.replace(even.find("keypoint_spacing=2"), 18, "keypoint_spacing=3");
  EXPECT_THAT(ParsePrepareOptionsKey(even),
              StatusIs(StatusCode::kInvalidArgument, "bad value '3' for field 'keypoint_spacing'"));
  std::string bad = PrepareOptionsKey(o);
  bad.replace(bad.find("speed_weight=0.5"), 16, "speed_weight=-1");
  EXPECT_THAT(ParsePrepareOptionsKey(bad),
              StatusIs(StatusCode::kInvalidArgument, "speed_weight must be finite and >= 0"));
  o.hands_weight = NAN;
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "hands_weight must be finite and >= 0"));
}

TEST(PrepareOptionsKeyTest, Version5TextAndRoundTrip) {
  // The default keeps its version 4 text: the rotation fields are off.
  EXPECT_EQ(PrepareOptionsKey(PrepareOptions{}).rfind("version=4;", 0), 0u);
  PrepareOptions o;
  o.rotation_weight = 40;
  EXPECT_EQ(PrepareOptionsKey(o),
            "version=5;joints=all;names=;root_relative=1;face_forward=0;body_scale=0;"
            "resample_hz=0;up_axis=1;delta=1;epsilon=0.1;keep_fraction=0.5;literal_rule2=0;"
            "feature=7;width=0;arm_weight=2;center=0;velocity_weight=0;trajectory_weight=1;"
            "canonical=0;gaps=0;rig_tables=;keypoint_spacing=2;clip_heading=0;"
            "speed_weight=0;hands_weight=0;relation_weight=0;rotation_weight=40;"
            "rotation_joints=all;rotation_names=;rotation_frame=1");
  PrepareOptions named = o;
  named.rotation_joints = JointSelection{JointGroup::kArms, {"Hand_L", "a,b"}};
  named.rotation_frame = RotationFrame::kTrunk;
  // A rotation field off its default is written too, even at weight 0.
  PrepareOptions local = PositionsPreset();
  local.rotation_frame = RotationFrame::kLocal;
  EXPECT_EQ(PrepareOptionsKey(local).rfind("version=5;", 0), 0u);
  for (const PrepareOptions& options : {o, named, local}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back,
                                 ParsePrepareOptionsKey(PrepareOptionsKey(options)));
    EXPECT_EQ(back, options);
  }
  EXPECT_NE(PrepareOptionsKey(named).find(";rotation_joints=arms;rotation_names=Hand_L,a%2Cb;"
                                          "rotation_frame=2"),
            std::string::npos);
  // Older keys get the off values; a version 4 key relabelled 5 lacks the new fields.
  std::string v4 = PrepareOptionsKey(PrepareOptions{});
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PrepareOptions back, ParsePrepareOptionsKey(v4));
  EXPECT_EQ(back.rotation_weight, 0);
  EXPECT_EQ(back.rotation_frame, RotationFrame::kHeading);
  v4.replace(0, 9, "version=5");
  EXPECT_THAT(ParsePrepareOptionsKey(v4),
              StatusIs(StatusCode::kInvalidArgument, "missing field 'rotation_weight'"));
  const std::string good = PrepareOptionsKey(o);
  const auto with = [&good](const std::string& from, const std::string& to) {
    std::string k = good;
    k.replace(k.find(from), from.size(), to);
    return k;
  };
  EXPECT_THAT(ParsePrepareOptionsKey(with("rotation_frame=1", "rotation_frame=3")),
              StatusIs(StatusCode::kInvalidArgument, "bad value '3' for field 'rotation_frame'"));
  EXPECT_THAT(
      ParsePrepareOptionsKey(with("rotation_joints=all", "rotation_joints=wings")),
      StatusIs(StatusCode::kInvalidArgument, "bad value 'wings' for field 'rotation_joints'"));
  EXPECT_THAT(ParsePrepareOptionsKey(with("rotation_weight=40", "rotation_weight=-1")),
              StatusIs(StatusCode::kInvalidArgument, "rotation_weight must be finite and >= 0"));
  o.rotation_frame = static_cast<RotationFrame>(3);
  EXPECT_THAT(ValidatePrepareOptions(o),
              StatusIs(StatusCode::kInvalidArgument, "unknown rotation frame 3"));
}

}  // namespace
}  // namespace mocapdb::engine
