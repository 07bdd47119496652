// Tests for importers/asf_amc_reader.h: the ASF grammar and the forward kinematics on a small
// hand-checked skeleton (exact positions, degrees and radians, channels), every error with its
// line, and the CMU subject 02 walk of ../shared/data/samples/asf_amc (bone lengths, feet on the
// floor once per step, forward travel, frame count).
#include "importers/asf_amc_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;
using testing::StatusIs;

const fs::path kAsfAmcDir = fs::path(MOCAPDB_SHARED_DATA) / "samples/asf_amc";

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Bone a: along +x, length 10, axis rotated 90 degrees about z, dof rx; bone b (child of a):
// along +y, length 5, dof rz. Bone c (child of the root): along -y, length 2, no dofs.
constexpr const char* kAsf = R"(# a comment
:version 1.10
:name tiny
:units
  mass 1.0
  length 1.0
  angle deg
:documentation
   two lines
   of text
:root
   order TX TY TZ RX RY RZ
   axis XYZ
   position 0 0 0
   orientation 0 0 0
:bonedata
  begin
     id 1
     name a
     direction 2 0 0
     length 10
     axis 0 0 90 XYZ
     dof rx
     limits (-180.0 180.0)
     bodymass 3.0
  end
  begin
     id 2
     name b
     direction 0 1 0
     length 5
     axis 0 0 0 XYZ
     dof rz ry
     limits (-inf inf)
            (-10 10)
  end
  begin
     id 3
     name c
     direction 0 -1 0
     length 2
     axis 0 0 0 ZYX
  end
:hierarchy
  begin
    root c a
    a b
  end
)";

TEST(AsfReaderTest, GrammarFieldsAndHierarchyOrder) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(AsfSkeleton asf, ParseAsf(kAsf, "tiny.asf"));
  EXPECT_EQ(asf.version, "1.10");
  EXPECT_EQ(asf.name, "tiny");
  EXPECT_EQ(asf.documentation, "two lines\nof text");
  EXPECT_EQ(asf.length, 1.0);
  EXPECT_TRUE(asf.degrees);
  EXPECT_DOUBLE_EQ(asf.metres_per_unit(), 0.0254);
  ASSERT_EQ(asf.root_order.size(), 6u);
  EXPECT_EQ(asf.root_order[3], AsfDof::kRx);
  ASSERT_EQ(asf.bones.size(), 3u);
  // Depth first in :hierarchy order: c, a, b.
  EXPECT_EQ(asf.bones[0].name, "c");
  EXPECT_EQ(asf.bones[0].parent, -1);
  EXPECT_EQ(asf.bones[0].axis_order, "ZYX");
  EXPECT_EQ(asf.bones[1].name, "a");
  EXPECT_EQ(asf.bones[1].id, 1);
  EXPECT_EQ(asf.bones[1].direction[0], 1.0);  // normalised
  EXPECT_EQ(asf.bones[1].axis[2], 90.0);
  EXPECT_EQ(asf.bones[2].name, "b");
  EXPECT_EQ(asf.bones[2].parent, 1);
  ASSERT_EQ(asf.bones[2].dofs.size(), 2u);
  EXPECT_EQ(asf.bones[2].dofs[0], AsfDof::kRz);
  ASSERT_EQ(asf.bones[2].limits.size(), 2u);
  EXPECT_EQ(asf.bones[2].limits[0].first, -HUGE_VAL);
  EXPECT_EQ(asf.bones[2].limits[1].second, 10.0);
  EXPECT_EQ(asf.FindBone("b"), 2);
  EXPECT_EQ(asf.FindBone("zz"), -1);
}

// Frame 1: root at (1, 2, 3), a rx 90, b rz 90. Frame 2: all zero (rest pose).
//   a: C = Rz(90), M = Rx(90): C M C^-1 = Ry(90), so a's end = root + Ry(90) (10, 0, 0)
//      = (1, 2, 3) + (0, 0, -10).
//   b: R = Ry(90) Rz(90): (0, 5, 0) -> Rz: (-5, 0, 0) -> Ry: (0, 0, 5); end (1, 2, -2).
//   c: (1, 2, 3) + (0, -2, 0) = (1, 0, 3). Units: 0.0254 m per unit.
constexpr const char* kAmc =
    ":FULLY-SPECIFIED\n:DEGREES\n1\nroot 1 2 3 0 0 0\na 90\nb 90 0\nc\n2\nroot 0 0 0 0 0 0\n"
    "a 0\nb 0 0\n";

void ExpectPosition(const Motion& m, int frame, const std::string& joint, double x, double y,
                    double z) {
  const int j = m.skeleton.FindJoint(joint);
  ASSERT_GE(j, 0) << joint;
  constexpr double kUnit = 0.0254;
  EXPECT_NEAR(m.positions(frame, 3 * j), x * kUnit, 1e-6) << joint;
  EXPECT_NEAR(m.positions(frame, 3 * j + 1), y * kUnit, 1e-6) << joint;
  EXPECT_NEAR(m.positions(frame, 3 * j + 2), z * kUnit, 1e-6) << joint;
}

TEST(AmcReaderTest, ForwardKinematicsHandChecked) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(AsfSkeleton asf, ParseAsf(kAsf, "tiny.asf"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m,
                               ParseAmc(kAmc, "dir/tiny_01.amc", asf, {.frame_rate_hz = 60}));
  EXPECT_EQ(m.name, "tiny_01");
  EXPECT_EQ(m.source, "dir/tiny_01.amc");
  EXPECT_EQ(m.format, "asf/amc");
  EXPECT_EQ(m.frame_rate_hz, 60.0);
  EXPECT_EQ(m.frame_count, 2);
  ASSERT_EQ(m.joint_count(), 4);
  EXPECT_EQ(m.skeleton.joints[0].name, "root");
  EXPECT_EQ(m.skeleton.joints[0].parent, -1);
  EXPECT_EQ(m.skeleton.joints[3].name, "b");
  EXPECT_EQ(m.skeleton.joints[3].parent, 2);
  EXPECT_EQ(m.skeleton.joints[1].parent, 0);
  EXPECT_DOUBLE_EQ(m.skeleton.joints[2].offset[0], 10 * 0.0254);
  EXPECT_DOUBLE_EQ(m.skeleton.joints[1].offset[1], -2 * 0.0254);
  ASSERT_EQ(m.skeleton.joints[3].channels.size(), 2u);
  EXPECT_EQ(m.skeleton.joints[3].channels[0], ChannelType::kZRotation);
  EXPECT_EQ(m.skeleton.joints[3].channels[1], ChannelType::kYRotation);
  EXPECT_EQ(m.skeleton.joints[0].channels[0], ChannelType::kXPosition);
  EXPECT_EQ(m.skeleton.channel_count(), 9);
  ASSERT_EQ(m.channels.size(), 18u);
  EXPECT_DOUBLE_EQ(m.channels[1], 2 * 0.0254);  // root TY in metres
  EXPECT_EQ(m.channels[6], 90.0);               // a rx in degrees
  EXPECT_EQ(m.channels[7], 90.0);               // b rz
  ExpectPosition(m, 0, "root", 1, 2, 3);
  ExpectPosition(m, 0, "a", 1, 2, -7);
  ExpectPosition(m, 0, "b", 1, 2, -2);
  ExpectPosition(m, 0, "c", 1, 0, 3);
  ExpectPosition(m, 1, "a", 10, 0, 0);
  ExpectPosition(m, 1, "b", 10, 5, 0);
}

TEST(AmcReaderTest, RadiansInAsfAndAmc) {
  std::string asf_text = kAsf;
  asf_text.replace(asf_text.find("angle deg"), 9, "angle rad");
  asf_text.replace(asf_text.find("axis 0 0 90 XYZ"), 15, "axis 0 0 1.5707963267948966 XYZ");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(AsfSkeleton asf, ParseAsf(asf_text, "tiny.asf"));
  EXPECT_FALSE(asf.degrees);
  // No :DEGREES keyword: the ASF's unit (radians) applies to the values.
  const std::string amc = "1\nroot 1 2 3 0 0 0\na 1.5707963267948966\nb 1.5707963267948966 0\n";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseAmc(amc, "r.amc", asf));
  EXPECT_EQ(m.frame_rate_hz, 120.0);  // the CMU default
  EXPECT_NEAR(m.channels[6], 90.0, 1e-12);
  ExpectPosition(m, 0, "a", 1, 2, -7);
  ExpectPosition(m, 0, "b", 1, 2, -2);
  // :DEGREES overrides the ASF's radians.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion d, ParseAmc(kAmc, "d.amc", asf));
  ExpectPosition(d, 0, "b", 1, 2, -2);
}

TEST(AsfReaderTest, ErrorsNameTheLine) {
  auto with = [](const std::string& from, const std::string& to) {
    std::string t = kAsf;
    t.replace(t.find(from), from.size(), to);
    return t;
  };
  EXPECT_THAT(ParseAsf(with("length 10", "length ten"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:21: malformed number 'ten' in length"));
  EXPECT_THAT(
      ParseAsf(with("direction 2 0 0", "direction 2 0"), "t.asf"),
      StatusIs(StatusCode::kInvalidArgument, "t.asf:20: direction needs 3 numbers, found 2"));
  EXPECT_THAT(ParseAsf(with("direction 2 0 0", "direction 0 0 0"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:20: direction is zero"));
  EXPECT_THAT(ParseAsf(with("axis 0 0 90 XYZ", "axis 0 0 90 XXZ"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument,
                       "t.asf:22: expected 'axis <x> <y> <z> <order of XYZ>'"));
  EXPECT_THAT(ParseAsf(with("dof rx\n", "dof rq\n"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument,
                       "t.asf:23: unknown dof 'rq' (expected rx ry rz tx ty tz l)"));
  EXPECT_THAT(ParseAsf(with("dof rx\n", "dof rx l\n"), "t.asf"),
              StatusIs(StatusCode::kNotSupported, "t.asf:23: the length dof 'l' is not supported"));
  EXPECT_THAT(ParseAsf(with("limits (-180.0 180.0)", "limits (-180.0 180.0) (1 2)"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:24: 2 limits for 1 dofs"));
  EXPECT_THAT(ParseAsf(with("name b", "name a"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:29: repeated bone name 'a'"));
  EXPECT_THAT(ParseAsf(with("    a b\n", "    a zz\n"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:47: unknown bone 'zz'"));
  EXPECT_THAT(ParseAsf(with("    a b\n", "    a b\n    c b\n"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:48: bone 'b' has two parents"));
  EXPECT_THAT(ParseAsf(with("    a b\n", ""), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument,
                       "t.asf:27: bone 'b' is not reached from the root in :hierarchy"));
  EXPECT_THAT(
      ParseAsf(with("  end\n  begin\n     id 3", "  begin\n     id 3"), "t.asf"),
      StatusIs(StatusCode::kInvalidArgument, "t.asf:36: 'begin' inside the bone block of line 27"));
  EXPECT_THAT(ParseAsf(with("angle deg", "angle grad"), "t.asf"),
              StatusIs(StatusCode::kInvalidArgument,
                       "t.asf:7: angle unit must be deg or rad, found 'grad'"));
  EXPECT_THAT(ParseAsf("hello\n", "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:1: expected a ':' keyword"));
  EXPECT_THAT(ParseAsf(":version 1\n", "t.asf"),
              StatusIs(StatusCode::kInvalidArgument, "t.asf:1: no :root section"));
}

TEST(AmcReaderTest, ErrorsNameTheLine) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(AsfSkeleton asf, ParseAsf(kAsf, "tiny.asf"));
  EXPECT_THAT(ParseAmc(kAmc, "m.amc", asf, {.frame_rate_hz = 0}),
              StatusIs(StatusCode::kInvalidArgument, "m.amc: frame rate must be positive"));
  EXPECT_THAT(
      ParseAmc("root 0 0 0 0 0 0\n", "m.amc", asf),
      StatusIs(StatusCode::kInvalidArgument, "m.amc:1: bone values before the first frame number"));
  EXPECT_THAT(ParseAmc("1\nroot 0 0 0 0 0 0\nzz 1\n", "m.amc", asf),
              StatusIs(StatusCode::kInvalidArgument, "m.amc:3: unknown bone 'zz'"));
  EXPECT_THAT(ParseAmc("1\na 1\na 2\n", "m.amc", asf),
              StatusIs(StatusCode::kInvalidArgument, "m.amc:3: bone 'a' twice in frame 1"));
  EXPECT_THAT(ParseAmc("1\nb 1\n", "m.amc", asf),
              StatusIs(StatusCode::kInvalidArgument, "m.amc:2: bone 'b' has 1 values, expected 2"));
  EXPECT_THAT(ParseAmc("1\na x1\n", "m.amc", asf),
              StatusIs(StatusCode::kInvalidArgument, "m.amc:2: malformed number 'x1'"));
  EXPECT_THAT(ParseAmc("1\na nan\n", "m.amc", asf),
              StatusIs(StatusCode::kInvalidArgument, "m.amc:2: malformed number 'nan'"));
  EXPECT_THAT(ParseAmc("1\na 1\n3\na 1\n", "m.amc", asf),
              StatusIs(StatusCode::kInvalidArgument, "m.amc:3: frame number 3 after 1"));
  EXPECT_THAT(ParseAmc(":FULLY-SPECIFIED\n:DEGREES\n", "m.amc", asf),
              StatusIs(StatusCode::kInvalidArgument, "m.amc:2: no frames"));
}

TEST(AmcReaderTest, HostileFrameCountIsBoundedByTheText) {
  std::string asf_text = ":root\n:bonedata\n";
  std::string hierarchy = ":hierarchy\nbegin\n root";
  for (int b = 0; b < 2000; ++b) {
    asf_text += "begin\nname b" + std::to_string(b) + "\ndirection 0 1 0\nlength 1\nend\n";
    hierarchy += " b" + std::to_string(b);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(AsfSkeleton asf, ParseAsf(asf_text + hierarchy + "\nend\n", "w"));
  std::string amc;
  for (int f = 1; f <= 20000; ++f) amc += std::to_string(f) + "\n";
  EXPECT_THAT(ParseAmc(amc, "w.amc", asf),
              StatusIs(StatusCode::kInvalidArgument,
                       "w.amc:312: 312 frames of 2001 joints are more than the text can"));
}

class CmuWalkTest : public ::testing::Test {
 protected:
  void SetUp() override { MOCAPDB_REQUIRE_SHARED_DATA(kAsfAmcDir); }
};

TEST_F(CmuWalkTest, BoneLengthsFeetAndTravel) {
  const std::string amc_text = Slurp(kAsfAmcDir / "02_01.amc");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(AsfSkeleton asf, ParseAsf(Slurp(kAsfAmcDir / "02.asf"), "02.asf"));
  EXPECT_EQ(asf.length, 0.45);
  ASSERT_EQ(asf.bones.size(), 30u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseAmc(amc_text, "02_01.amc", asf));
  // Frame count equals the AMC's frame-number lines.
  int expected_frames = 0;
  std::istringstream lines(amc_text);
  for (std::string line; std::getline(lines, line);) {
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    expected_frames += !line.empty() && std::all_of(line.begin(), line.end(),
                                                    [](char c) { return c >= '0' && c <= '9'; });
  }
  EXPECT_EQ(expected_frames, 343);
  EXPECT_EQ(m.frame_count, expected_frames);
  EXPECT_EQ(m.joint_count(), 31);
  const double unit = 0.0254 / 0.45;
  // Bone lengths: offsets exactly length * unit, and every frame keeps them (float positions).
  for (size_t b = 0; b < asf.bones.size(); ++b) {
    const Joint& j = m.skeleton.joints[b + 1];
    const double expected = asf.bones[b].length * unit;
    const double offset = std::hypot(j.offset[0], j.offset[1], j.offset[2]);
    EXPECT_NEAR(offset, expected, 1e-15) << j.name;
    for (int f = 0; f < m.frame_count; f += 7) {
      const auto child = m.positions.row(f).segment<3>(3 * (b + 1)).cast<double>();
      const auto parent = m.positions.row(f).segment<3>(3 * j.parent).cast<double>();
      EXPECT_NEAR((child - parent).norm(), expected, 2e-6) << j.name << " frame " << f;
    }
  }
  // Feet: in every 0.5 s window the lower foot comes down to the floor (a foot is down at
  // every step; Y is up). The capture's floor is not level: the root's TY values rise by one
  // ASF unit (5.6 cm) along the walk, and the foot minima rise with them. So each window's
  // minimum lies within 7 cm of the global one, and the rise of the foot minima from the first
  // window to the last matches the root's rise within 3 cm.
  const int lf = m.skeleton.FindJoint("ltoes");
  const int rf = m.skeleton.FindJoint("rtoes");
  const int head = m.skeleton.FindJoint("head");
  ASSERT_GE(lf, 0);
  ASSERT_GE(rf, 0);
  std::vector<float> foot(m.frame_count);
  for (int f = 0; f < m.frame_count; ++f) {
    foot[f] = std::min(m.positions(f, 3 * lf + 1), m.positions(f, 3 * rf + 1));
  }
  const float floor = *std::min_element(foot.begin(), foot.end());
  EXPECT_NEAR(floor, 0.0f, 0.05f);
  std::vector<float> window_low;
  for (int start = 0; start + 60 <= m.frame_count; start += 60) {
    window_low.push_back(*std::min_element(foot.begin() + start, foot.begin() + start + 60));
    EXPECT_LT(window_low.back() - floor, 0.07f) << "frames " << start << ".." << start + 59;
  }
  auto root_y = [&](int first) {
    float low = 1e9f;
    for (int f = first; f < first + 60; ++f) low = std::min(low, m.positions(f, 1));
    return low;
  };
  const int last_window = 60 * (static_cast<int>(window_low.size()) - 1);
  EXPECT_NEAR(window_low.back() - window_low.front(), root_y(last_window) - root_y(0), 0.03f);
  // Each foot also leaves the floor: the left toes rise at least 8 cm at some point.
  float left_max = 0;
  for (int f = 0; f < m.frame_count; ++f) left_max = std::max(left_max, m.positions(f, 3 * lf + 1));
  EXPECT_GT(left_max - floor, 0.08f);
  // The head stays 1.5-1.7 m up; the root travels more than 3 m horizontally.
  for (int f = 0; f < m.frame_count; ++f) {
    EXPECT_GT(m.positions(f, 3 * head + 1), 1.5f);
    EXPECT_LT(m.positions(f, 3 * head + 1), 1.7f);
  }
  const int last = m.frame_count - 1;
  const double travel = std::hypot(m.positions(last, 0) - m.positions(0, 0),
                                   m.positions(last, 2) - m.positions(0, 2));
  EXPECT_GT(travel, 3.0);
  EXPECT_LT(travel, 4.0);
}

}  // namespace
}  // namespace mocapdb
