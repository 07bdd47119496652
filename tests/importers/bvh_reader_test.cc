// Tests for importers/bvh_reader.h: every grammar point on small hand-written files, and every
// kind of bad input with its exact message (file, 1-based line, expected vs found).
#include "importers/bvh_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <string>

#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using testing::IsOk;
using testing::StatusIs;

// Line numbers of kRig, used by the error tests below:
//  1 HIERARCHY      6 JOINT Chest   11 {            16 MOTION
//  2 ROOT Hips      7 {             12 OFFSET 0 5 0 17 Frames: 2
//  3 {              8 OFFSET 0 10 0 13 }            18 Frame Time: 0.04
//  4 OFFSET 0 0 0   9 CHANNELS 3    14 }            19 frame 0
//  5 CHANNELS 6    10 End Site      15 }            20 frame 1
constexpr const char* kHierarchy =
    "HIERARCHY\n"
    "ROOT Hips\n"
    "{\n"
    "  OFFSET 0 0 0\n"
    "  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n"
    "  JOINT Chest\n"
    "  {\n"
    "    OFFSET 0 10 0\n"
    "    CHANNELS 3 Zrotation Xrotation Yrotation\n"
    "    End Site\n"
    "    {\n"
    "      OFFSET 0 5 0\n"
    "    }\n"
    "  }\n"
    "}\n";
constexpr const char* kMotionPart =
    "MOTION\n"
    "Frames: 2\n"
    "Frame Time: 0.04\n"
    "1 2 3 0 0 0 0 0 0\n"
    "4 5 6 0 0 0 0 0 0\n";

std::string Rig() { return std::string(kHierarchy) + kMotionPart; }

// Replaces the first occurrence of `from` in `text` (which must be there).
std::string Replace(std::string text, const std::string& from, const std::string& to) {
  const size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

// The message of parsing `text` as "t.bvh"; "OK" when it parses.
std::string ErrorOf(const std::string& text) {
  Result<Motion> m = ParseBvh(text, "t.bvh");
  return m.ok() ? "OK" : std::string(m.status().message());
}

void ExpectPosition(const Motion& m, int frame, int joint, float x, float y, float z) {
  EXPECT_NEAR(m.positions(frame, 3 * joint + 0), x, 1e-5)
      << "frame " << frame << " joint " << joint;
  EXPECT_NEAR(m.positions(frame, 3 * joint + 1), y, 1e-5)
      << "frame " << frame << " joint " << joint;
  EXPECT_NEAR(m.positions(frame, 3 * joint + 2), z, 1e-5)
      << "frame " << frame << " joint " << joint;
}

TEST(BvhReaderTest, ParsesSmallRig) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(Rig(), "clips/walk.bvh"));
  EXPECT_EQ(m.name, "walk");
  EXPECT_EQ(m.source, "clips/walk.bvh");
  EXPECT_EQ(m.format, "bvh");
  EXPECT_EQ(m.frame_count, 2);
  EXPECT_DOUBLE_EQ(m.frame_rate_hz, 25.0);
  ASSERT_EQ(m.joint_count(), 3);
  EXPECT_EQ(m.skeleton.joints[0].name, "Hips");
  EXPECT_EQ(m.skeleton.joints[0].parent, -1);
  EXPECT_EQ(m.skeleton.joints[1].name, "Chest");
  EXPECT_EQ(m.skeleton.joints[1].parent, 0);
  EXPECT_EQ(m.skeleton.joints[2].name, "Chest_End");
  EXPECT_EQ(m.skeleton.joints[2].parent, 1);
  EXPECT_TRUE(m.skeleton.joints[2].end_site);
  EXPECT_TRUE(m.skeleton.joints[2].channels.empty());
  EXPECT_EQ(m.skeleton.joints[1].offset, (std::array<double, 3>{0, 10, 0}));
  EXPECT_EQ(m.skeleton.joints[1].channels,
            (std::vector<ChannelType>{ChannelType::kZRotation, ChannelType::kXRotation,
                                      ChannelType::kYRotation}));
  EXPECT_EQ(m.channels,
            (std::vector<double>{1, 2, 3, 0, 0, 0, 0, 0, 0, 4, 5, 6, 0, 0, 0, 0, 0, 0}));
  ASSERT_EQ(m.positions.rows(), 2);
  ASSERT_EQ(m.positions.cols(), 9);
  ExpectPosition(m, 0, 0, 1, 2, 3);
  ExpectPosition(m, 0, 1, 1, 12, 3);
  ExpectPosition(m, 0, 2, 1, 17, 3);
  ExpectPosition(m, 1, 2, 4, 20, 6);
}

TEST(BvhReaderTest, PositionsCanBeSkipped) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(Rig(), "t.bvh", BvhParseOptions{false}));
  EXPECT_EQ(m.positions.size(), 0);
  EXPECT_EQ(m.channels.size(), 18u);
  EXPECT_EQ(m.joint_count(), 3);
}

TEST(BvhReaderTest, AcceptsTabsCrlfBlankLinesExponentsPlusSignAndBom) {
  std::string text = "\xEF\xBB\xBF" + Rig();
  text = Replace(text, "1 2 3 0 0 0 0 0 0\n", "\n\n1e0\t+2 0.3E1 -0 0 0 0 0 0\n\n");
  text = Replace(text, "OFFSET 0 10 0", "OFFSET\t0\t1.0e+1\t0");
  std::string crlf;
  for (char c : text) {
    if (c == '\n') crlf += '\r';
    crlf += c;
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(crlf, "t.bvh"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion plain, ParseBvh(Rig(), "t.bvh"));
  EXPECT_EQ(m.frame_count, 2);
  EXPECT_EQ(m.channels, plain.channels);
  EXPECT_EQ(m.positions, plain.positions);
}

TEST(BvhReaderTest, KeywordsAndChannelNamesIgnoreCase) {
  std::string text = Replace(Rig(), "Zrotation Xrotation Yrotation\n    End",
                             "ZROTATION xrotation Yrotation\n    End");
  text = Replace(text, "End Site", "END SITE");
  text = Replace(text, "Frame Time:", "FRAME TIME:");
  EXPECT_EQ(ErrorOf(text), "OK");
}

TEST(BvhReaderTest, FrameRateSnapsToNearbyInteger) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m30, ParseBvh(Replace(Rig(), "0.04", "0.0333333"), "t.bvh"));
  EXPECT_DOUBLE_EQ(m30.frame_rate_hz, 30.0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m120, ParseBvh(Replace(Rig(), "0.04", ".0083333"), "t.bvh"));
  EXPECT_DOUBLE_EQ(m120.frame_rate_hz, 120.0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion odd, ParseBvh(Replace(Rig(), "0.04", "0.0123"), "t.bvh"));
  EXPECT_DOUBLE_EQ(odd.frame_rate_hz, 1 / 0.0123);
}

TEST(BvhReaderTest, JointWithoutChannelsAndPartialPositionChannels) {
  const std::string text =
      "HIERARCHY\nROOT R\n{\n OFFSET 1 2 3\n CHANNELS 0\n"
      " JOINT A\n {\n  OFFSET 5 6 7\n  CHANNELS 1 Yposition\n"
      "  JOINT B\n  {\n   OFFSET 1 1 1\n  }\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 0.5\n-10\n";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(text, "t.bvh"));
  EXPECT_EQ(m.skeleton.channel_count(), 1);
  EXPECT_TRUE(m.skeleton.joints[2].channels.empty());  // no CHANNELS line at all
  EXPECT_FALSE(m.skeleton.joints[2].end_site);
  ExpectPosition(m, 0, 0, 1, 2, 3);    // no channels: the OFFSET
  ExpectPosition(m, 0, 1, 6, -8, 10);  // Y replaced by the channel, X and Z from the OFFSET
  ExpectPosition(m, 0, 2, 7, -7, 11);
}

TEST(BvhReaderTest, EndSiteNamesAreMadeUnique) {
  const std::string text =
      "HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n CHANNELS 1 Xrotation\n"
      " End Site\n {\n  OFFSET 0 1 0\n }\n End Site\n {\n  OFFSET 0 2 0\n }\n"
      " JOINT A_End\n {\n  OFFSET 1 0 0\n }\n}\n"
      "MOTION\nFrames: 1\nFrame Time: 1\n0\n";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseBvh(text, "t.bvh"));
  ASSERT_EQ(m.joint_count(), 4);
  EXPECT_EQ(m.skeleton.joints[1].name, "A_End_2");
  EXPECT_EQ(m.skeleton.joints[2].name, "A_End_3");
  EXPECT_EQ(m.skeleton.joints[3].name, "A_End");
  EXPECT_FALSE(m.skeleton.joints[3].end_site);
}

// --- bad input: each with its exact message ---

TEST(BvhReaderTest, EmptyText) {
  EXPECT_THAT(ParseBvh("", "t.bvh"), StatusIs(StatusCode::kInvalidArgument,
                                              "t.bvh:1: expected 'HIERARCHY', found end of file"));
}

TEST(BvhReaderTest, TruncatedInHierarchy) {
  const std::string text =
      std::string(kHierarchy).substr(0, std::string(kHierarchy).find("    End"));
  EXPECT_EQ(ErrorOf(text),
            "t.bvh:9: unexpected end of file in joint 'Chest' (opened at line 7): expected '}'");
  EXPECT_EQ(ErrorOf("HIERARCHY\nROOT"), "t.bvh:2: expected a joint name, found end of file");
  EXPECT_EQ(ErrorOf("HIERARCHY\nROOT Hips\n{\n OFFSET 0 0"),
            "t.bvh:4: expected a finite number, found end of file");
}

TEST(BvhReaderTest, TruncatedInMotionHeader) {
  EXPECT_EQ(ErrorOf(kHierarchy), "t.bvh:15: expected 'MOTION', found end of file");
  EXPECT_EQ(ErrorOf(std::string(kHierarchy) + "MOTION\nFrames:"),
            "t.bvh:17: expected a frame count, found end of file");
  EXPECT_EQ(ErrorOf(std::string(kHierarchy) + "MOTION\nFrames: 2\n"),
            "t.bvh:17: expected 'Frame Time:', found end of file");
  EXPECT_EQ(ErrorOf(std::string(kHierarchy) + "MOTION\nFrames: 2\nFrame Time:"),
            "t.bvh:18: expected a Frame Time in seconds, found end of file");
}

TEST(BvhReaderTest, TruncatedInFrames) {
  EXPECT_THAT(ParseBvh(Replace(Rig(), "Frames: 2", "Frames: 5"), "t.bvh"),
              StatusIs(StatusCode::kInvalidArgument, "t.bvh:20: expected 5 frames, found 2"));
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0 0 0 0 0 0\n", "")),
            "t.bvh:19: expected 2 frames, found 1");
  EXPECT_EQ(ErrorOf(std::string(kHierarchy) + "MOTION\nFrames: 2\nFrame Time: 0.04\n"),
            "t.bvh:18: expected 2 frames, found 0");
}

TEST(BvhReaderTest, HugeFrameClaimIsNotTrusted) {
  // Must fail on the missing data, not by reserving 10^9 frames.
  EXPECT_EQ(ErrorOf(Replace(Rig(), "Frames: 2", "Frames: 1000000000")),
            "t.bvh:20: expected 1000000000 frames, found 2");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "Frames: 2", "Frames: 99999999999")),
            "t.bvh:17: Frames: 99999999999 is too large");
}

TEST(BvhReaderTest, FrameWithTooFewOrTooManyValues) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0 0 0 0 0 0", "4 5 6 0 0 0 0 0")),
            "t.bvh:20: frame 1 has 8 values, expected 9");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0 0 0 0 0 0", "4 5 6 0 0 0 0 0 0 7 8")),
            "t.bvh:20: frame 1 has 11 values, expected 9");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "1 2 3 0 0 0 0 0 0\n", "1 2 3 0\n0 0 0 0 0\n")),
            "t.bvh:19: frame 0 has 4 values, expected 9");
}

TEST(BvhReaderTest, DataAfterLastFrame) {
  EXPECT_EQ(ErrorOf(Rig() + "\n7 8 9 0 0 0 0 0 0\n"),
            "t.bvh:22: expected 2 frames, found more data after the last one");
  EXPECT_EQ(ErrorOf(Rig() + "\n\n  \r\n"), "OK");  // trailing blank lines are fine
}

TEST(BvhReaderTest, UnknownChannel) {
  EXPECT_THAT(ParseBvh(Replace(Rig(), "Zrotation Xrotation Yrotation\n    End",
                               "Zrotation Xrotaton Yrotation\n    End"),
                       "t.bvh"),
              StatusIs(StatusCode::kInvalidArgument, "t.bvh:9: unknown channel 'Xrotaton'"));
}

TEST(BvhReaderTest, ChannelCountDoesNotMatchNames) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "CHANNELS 3", "CHANNELS 4")),
            "t.bvh:9: CHANNELS count is 4 but 3 channel names follow");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "CHANNELS 3", "CHANNELS 2")),
            "t.bvh:9: CHANNELS count is 2 but more channel names follow");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "CHANNELS 3", "CHANNELS three")),
            "t.bvh:9: expected a channel count, found 'three'");
}

TEST(BvhReaderTest, MoreThanSixChannels) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "CHANNELS 6", "CHANNELS 7")),
            "t.bvh:5: CHANNELS count must be 0 to 6, found 7");
  EXPECT_EQ(
      ErrorOf(Replace(Rig(), "CHANNELS 3 Zrotation Xrotation", "CHANNELS 3 Zrotation Zrotation")),
      "t.bvh:9: channel 'Zrotation' listed twice in joint 'Chest'");
}

TEST(BvhReaderTest, UnbalancedBraces) {
  // One '}' too few: MOTION arrives inside the root.
  EXPECT_EQ(ErrorOf(Replace(Rig(), "  }\n}\n", "  }\n")),
            "t.bvh:15: missing '}' for joint 'Hips' opened at line 3");
  // One '}' too many.
  EXPECT_EQ(ErrorOf(Replace(Rig(), "  }\n}\n", "  }\n}\n}\n")),
            "t.bvh:16: unbalanced '}' after the ROOT joint's closing brace");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "  JOINT Chest\n  {\n", "  JOINT Chest\n")),
            "t.bvh:7: expected '{' after joint 'Chest', found 'OFFSET'");
}

TEST(BvhReaderTest, NanAndInfAreRejected) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0", "4 nan 6 0")),
            "t.bvh:20: frame 1: expected a finite number, found 'nan'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0", "4 -inf 6 0")),
            "t.bvh:20: frame 1: expected a finite number, found '-inf'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0", "4 1e999 6 0")),
            "t.bvh:20: frame 1: expected a finite number, found '1e999'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "OFFSET 0 10 0", "OFFSET 0 NaN 0")),
            "t.bvh:8: expected a finite number, found 'NaN'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "0.04", "inf")),
            "t.bvh:18: expected a Frame Time in seconds, found 'inf'");
}

TEST(BvhReaderTest, GarbageWhereANumberIsExpected) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "OFFSET 0 10 0", "OFFSET 0 abc 0")),
            "t.bvh:8: expected a finite number, found 'abc'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0", "4 5x 6 0")),
            "t.bvh:20: frame 1: expected a finite number, found '5x'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0", "4 5 1.2.3 0")),
            "t.bvh:20: frame 1: expected a finite number, found '1.2.3'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "4 5 6 0", "4 5 +-6 0")),
            "t.bvh:20: frame 1: expected a finite number, found '+-6'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "Frames: 2", "Frames: 2.5")),
            "t.bvh:17: expected a frame count, found '2.5'");
}

TEST(BvhReaderTest, ZeroFrames) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "Frames: 2", "Frames: 0")),
            "t.bvh:17: expected at least 1 frame, found Frames: 0");
}

TEST(BvhReaderTest, MissingFrameTime) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "Frame Time: 0.04\n", "")),
            "t.bvh:18: expected 'Frame Time:', found '1'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "Frame Time:", "Frame Rate:")),
            "t.bvh:18: expected 'Time:', found 'Rate:'");
}

TEST(BvhReaderTest, NonPositiveFrameTime) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "0.04", "0")), "t.bvh:18: Frame Time must be > 0, found 0");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "0.04", "-0.1")),
            "t.bvh:18: Frame Time must be > 0, found -0.1");
}

TEST(BvhReaderTest, DuplicateJointName) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "JOINT Chest", "JOINT Hips")),
            "t.bvh:6: duplicate joint name 'Hips'");
}

TEST(BvhReaderTest, StructuralMistakes) {
  EXPECT_EQ(ErrorOf(Replace(Rig(), "OFFSET 0 5 0", "OFFSET 0 5 0\n CHANNELS 1 Xrotation")),
            "t.bvh:13: End Site of 'Chest' cannot have CHANNELS");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "    OFFSET 0 10 0\n", "")),
            "t.bvh:13: joint 'Chest' has no OFFSET");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "OFFSET 0 10 0", "OFFSET 0 10 0\nOFFSET 0 1 0")),
            "t.bvh:9: joint 'Chest' has a second OFFSET");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "End Site", "End Sight")),
            "t.bvh:10: expected 'Site' after 'End', found 'Sight'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "JOINT Chest", "JOIN Chest")),
            "t.bvh:6: expected OFFSET, CHANNELS, JOINT, End Site or '}' in joint 'Hips', found "
            "'JOIN'");
  EXPECT_EQ(ErrorOf(Replace(Rig(), "0.04\n", "0.04 1 2 3\n")),
            "t.bvh:18: expected the first frame on the line after Frame Time, found '1'");
}

TEST(BvhReaderTest, SeveralRootsAreNotSupported) {
  const std::string two_roots =
      std::string(kHierarchy) + "ROOT Other\n{\n OFFSET 0 0 0\n}\n" + kMotionPart;
  EXPECT_THAT(ParseBvh(two_roots, "t.bvh"),
              StatusIs(StatusCode::kNotSupported, "t.bvh:16: several ROOTs are not supported"));
}

TEST(BvhReaderTest, HierarchyWithoutChannelsIsNotSupported) {
  EXPECT_THAT(ParseBvh("HIERARCHY\nROOT A\n{\n OFFSET 0 0 0\n}\nMOTION\nFrames: 1\n"
                       "Frame Time: 1\n\n",
                       "t.bvh"),
              StatusIs(StatusCode::kNotSupported, "t.bvh:6: the hierarchy has no channels"));
}

}  // namespace
}  // namespace mocapdb
