// End-to-end tests of the importers on the reference data (../shared/data): every Bandai Namco
// clip parses, file-name labels give the documented counts, forward kinematics agrees with the
// physical facts in data/README.md, and the CMU sample (another rig) parses plausibly.
// Skipped, with a message, only when the data folder is absent.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <string>

#include "importers/bvh_reader.h"
#include "importers/labels.h"
#include "importers/motion_files.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;

const fs::path kBandai = fs::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1/data";
const fs::path kCmu = fs::path(MOCAPDB_SHARED_DATA) / "samples/bvh/131_01.bvh";

double BoneLength(const Motion& m, int frame, int joint) {
  const int parent = m.skeleton.joints[joint].parent;
  double sum = 0;
  for (int a = 0; a < 3; ++a) {
    const double d = double{m.positions(frame, 3 * joint + a)} - m.positions(frame, 3 * parent + a);
    sum += d * d;
  }
  return std::sqrt(sum);
}

// True when joint j's position channels (if any) hold the same values in every frame: only then
// is the link to its parent a rigid bone (Bandai's Hips carry the trajectory; their link to the
// file's ROOT changes length by design).
bool HasFixedTranslation(const Motion& m, int j) {
  const int per_frame = m.skeleton.channel_count();
  const int first = m.skeleton.channel_offset(j);
  const std::vector<ChannelType>& channels = m.skeleton.joints[j].channels;
  for (size_t c = 0; c < channels.size(); ++c) {
    if (!IsPosition(channels[c])) continue;
    for (int f = 1; f < m.frame_count; ++f) {
      if (m.channels[f * per_frame + first + c] != m.channels[first + c]) return false;
    }
  }
  return true;
}

// Every bone keeps its frame-0 length in every frame, to `relative` of its length. Positions are
// floats: an absolute floor of 4 float ulps of the largest coordinate covers bones whose ends
// sit far from the origin (Bandai clips travel up to about 5 m).
void ExpectConstantBoneLengths(const Motion& m, double relative) {
  const double magnitude = m.positions.cwiseAbs().maxCoeff();
  const double floor = 4 * magnitude * std::numeric_limits<float>::epsilon();
  for (int j = 1; j < m.joint_count(); ++j) {
    if (!HasFixedTranslation(m, j)) continue;
    const double rest = BoneLength(m, 0, j);
    double worst = 0;
    for (int f = 1; f < m.frame_count; ++f)
      worst = std::max(worst, std::abs(BoneLength(m, f, j) - rest));
    EXPECT_LE(worst, std::max(relative * rest, floor))
        << m.name << ": bone " << m.skeleton.joints[j].name << " of length " << rest;
  }
}

TEST(BandaiNamcoTest, All174ClipsParseWithOneSkeleton) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(FoundFiles found, FindMotionFiles({kBandai}));
  ASSERT_EQ(found.motions.size(), 174u);
  int total_frames = 0;
  for (const fs::path& path : found.motions) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(path));
    EXPECT_EQ(m.joint_count(), 27) << path;  // 22 named joints + 5 End Sites
    EXPECT_EQ(m.skeleton.channel_count(), 132) << path;
    EXPECT_DOUBLE_EQ(m.frame_rate_hz, 30.0) << path;
    EXPECT_EQ(m.positions.rows(), m.frame_count) << path;
    ExpectConstantBoneLengths(m, 1e-5);
    total_frames += m.frame_count;
  }
  EXPECT_GT(total_frames, 30000);
  EXPECT_LT(total_frames, 42000);
}

TEST(BandaiNamcoTest, OrphanSidecarIsFound) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(FoundFiles found, FindMotionFiles({kBandai}));
  EXPECT_THAT(found.orphan_sidecars,
              ::testing::ElementsAre(kBandai / "dataset-1_dance-long_normal_001.json"));
}

TEST(BandaiNamcoTest, FileNameLabelsGiveTheDocumentedCounts) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(FoundFiles found, FindMotionFiles({kBandai}));
  std::map<std::string, int> contents, styles;
  int sidecars = 0;
  for (const fs::path& path : found.motions) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        Labels labels,
        LabelsFromPattern("{dataset}_{content}_{style}_{take}", path.stem().string()));
    EXPECT_EQ(labels["dataset"], "dataset-1");
    ++contents[labels["content"]];
    ++styles[labels["style"]];
    // Every sidecar agrees with the file name once its list lines are resolved.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto sidecar, ReadSidecarLabels(path, labels));
    if (!sidecar) continue;
    ++sidecars;
    EXPECT_THAT(sidecar->warnings, ::testing::ElementsAre()) << path;
    for (const auto& [key, value] : sidecar->labels) EXPECT_EQ(value, labels[key]) << path;
  }
  EXPECT_EQ(contents.size(), 16u);
  EXPECT_EQ(styles.size(), 15u);
  EXPECT_EQ(contents["walk"], 30);
  EXPECT_EQ(contents["bow"], 15);
  EXPECT_EQ(contents["punch"], 2);
  EXPECT_EQ(styles["normal"], 20);
  EXPECT_EQ(styles["sad"], 11);
  // data/README.md says 46 clips have a sidecar; in fact all 174 do (175 .json files, one the
  // orphan), and every one agrees with its file name.
  EXPECT_EQ(sidecars, 174);
}

TEST(BandaiNamcoTest, WalkMatchesPhysicalFacts) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(kBandai / "dataset-1_walk_normal_001.bvh"));
  ASSERT_EQ(m.frame_count, 195);
  int named = 0;
  for (const Joint& j : m.skeleton.joints) named += j.end_site ? 0 : 1;
  EXPECT_EQ(named, 22);
  const int hips = m.skeleton.FindJoint("Hips");
  const int head = m.skeleton.FindJoint("Head");
  const int toes[] = {m.skeleton.FindJoint("Toes_L"), m.skeleton.FindJoint("Toes_R"),
                      m.skeleton.FindJoint("Toes_L_End"), m.skeleton.FindJoint("Toes_R_End")};
  ASSERT_GE(hips, 0);
  ASSERT_GE(head, 0);
  for (int t : toes) ASSERT_GE(t, 0);
  auto y = [&](int f, int j) { return m.positions(f, 3 * j + 1); };
  // data/README.md rounds the ranges: the Hips' own Yposition channel spans 88.06-92.48 and the
  // toes reach 14.53, so the upper bounds here are 92.5 and 14.6 (the physics is unchanged).
  for (int f = 0; f < m.frame_count; ++f) {
    EXPECT_GE(y(f, hips), 88) << f;
    EXPECT_LE(y(f, hips), 92.5) << f;
    EXPECT_GE(y(f, head), 135) << f;
    EXPECT_LE(y(f, head), 140) << f;
    for (int t : toes) {
      EXPECT_GE(y(f, t), 4) << f;
      EXPECT_LE(y(f, t), 14.6) << f;
    }
    // The file's ROOT stays at the origin; the pelvis (Hips) carries the trajectory.
    EXPECT_EQ(m.positions.row(f).head<3>().norm(), 0.0f);
  }
  // Horizontal path of the hips per second, in m/s.
  double path_cm = 0;
  for (int f = 1; f < m.frame_count; ++f) {
    const double dx = m.positions(f, 3 * hips) - m.positions(f - 1, 3 * hips);
    const double dz = m.positions(f, 3 * hips + 2) - m.positions(f - 1, 3 * hips + 2);
    path_cm += std::hypot(dx, dz);
  }
  const double speed_m_s = path_cm / 100 / ((m.frame_count - 1) / m.frame_rate_hz);
  EXPECT_NEAR(speed_m_s, 1.26, 0.04);
  RecordProperty("hips_speed_m_s", std::to_string(speed_m_s));
  // Body height: the bone chain from the toe tip up through the hips to the head's end. The rig
  // has no head-top point (Head's End Site has OFFSET 0 0 0), so this measure, 146.2 cm, falls
  // short of the person's height by the skull: the bounds are 140-200, not 150-200.
  auto chain = [&](int from, int to) {  // sum of bone lengths from `from` up to ancestor `to`
    double sum = 0;
    for (int j = from; j != to; j = m.skeleton.joints[j].parent) sum += BoneLength(m, 0, j);
    return sum;
  };
  const double height = chain(m.skeleton.FindJoint("Head_End"), hips) + chain(toes[2], hips);
  RecordProperty("body_height_cm", std::to_string(height));
  EXPECT_GE(height, 140);
  EXPECT_LE(height, 200);
}

TEST(BandaiNamcoTest, BowKeepsTheToesOnTheFloor) {
  MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(kBandai / "dataset-1_bow_normal_001.bvh"));
  for (const char* name : {"Toes_L", "Toes_R"}) {
    const int t = m.skeleton.FindJoint(name);
    ASSERT_GE(t, 0);
    for (int f = 0; f < m.frame_count; ++f) {
      // data/README.md says 4.2-4.9; the lowest toe height is in fact 4.17.
      EXPECT_GE(m.positions(f, 3 * t + 1), 4.1) << name << " frame " << f;
      EXPECT_LE(m.positions(f, 3 * t + 1), 4.9) << name << " frame " << f;
    }
  }
}

TEST(CmuSampleTest, ParsesThe31JointRig) {
  MOCAPDB_REQUIRE_SHARED_DATA(kCmu);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ReadMotionFile(kCmu));
  EXPECT_DOUBLE_EQ(m.frame_rate_hz, 120.0);
  EXPECT_EQ(m.frame_count, 994);
  // data/README.md says every non-root joint has Zrotation Yrotation Xrotation; the file in fact
  // gives the 12 arm joints (shoulder to fingers and thumbs) Zrotation Xrotation Yrotation.
  const std::vector<ChannelType> zyx = {ChannelType::kZRotation, ChannelType::kYRotation,
                                        ChannelType::kXRotation};
  const std::vector<ChannelType> zxy = {ChannelType::kZRotation, ChannelType::kXRotation,
                                        ChannelType::kYRotation};
  int named = 0, zyx_count = 0, zxy_count = 0;
  for (const Joint& j : m.skeleton.joints) {
    if (j.end_site) continue;
    ++named;
    if (j.parent < 0) {
      EXPECT_EQ(j.name, "Hips");
      EXPECT_EQ(j.channels.size(), 6u);
    } else {
      zyx_count += j.channels == zyx;
      zxy_count += j.channels == zxy;
    }
  }
  EXPECT_EQ(zyx_count, 18);
  EXPECT_EQ(zxy_count, 12);
  EXPECT_EQ(named, 31);
  ExpectConstantBoneLengths(m, 1e-5);
  // Plausible: the head stays above the hips, which stay above the feet.
  const int head = m.skeleton.FindJoint("Head");
  const int hips = m.skeleton.FindJoint("Hips");
  const int foot = m.skeleton.FindJoint("LeftAnkle");
  ASSERT_GE(head, 0);
  ASSERT_GE(foot, 0);
  for (int f = 0; f < m.frame_count; f += 10) {
    EXPECT_GT(m.positions(f, 3 * head + 1), m.positions(f, 3 * hips + 1)) << f;
    EXPECT_GT(m.positions(f, 3 * hips + 1), m.positions(f, 3 * foot + 1)) << f;
  }
}

}  // namespace
}  // namespace mocapdb
