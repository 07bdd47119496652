// End-to-end test of the archive on the real data (../shared/data/bandai-namco-1, see its
// README): all 174 BVH clips parsed by importers/bvh_reader.h, stored, filtered by their
// file-name labels, loaded back and imported a second time (every clip skipped).
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <map>
#include <set>
#include <sstream>

#include "importers/bvh_reader.h"
#include "storage/archive.h"
#include "storage/content_hash.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using testing::IsOk;

const std::filesystem::path kDataDir =
    std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";

struct Clip {
  std::filesystem::path path;
  std::string bytes;
  Motion motion;
};

// "dataset-1_walk-back_normal_001" -> content "walk-back", style "normal".
Labels LabelsFromStem(const std::string& stem) {
  const size_t a = stem.find('_');
  const size_t b = stem.find('_', a + 1);
  const size_t c = stem.find('_', b + 1);
  return {{"content", stem.substr(a + 1, b - a - 1)}, {"style", stem.substr(b + 1, c - b - 1)}};
}

TEST(ArchiveBvhTest, RealClipsRoundTripAndReimportIsSkipped) {
  MOCAPDB_REQUIRE_SHARED_DATA(kDataDir);
  std::vector<Clip> clips;
  for (const auto& entry : std::filesystem::directory_iterator(kDataDir)) {
    if (entry.path().extension() != ".bvh") continue;
    Clip clip;
    clip.path = entry.path();
    clip.bytes = testing::ReadBytes(entry.path());
    MOCAPDB_ASSERT_OK_AND_ASSIGN(clip.motion, ParseBvh(clip.bytes, entry.path().string()));
    clip.motion.labels = LabelsFromStem(entry.path().stem().string());
    clips.push_back(std::move(clip));
  }
  std::sort(clips.begin(), clips.end(),
            [](const Clip& a, const Clip& b) { return a.path < b.path; });
  ASSERT_EQ(clips.size(), 174u);

  testing::ScratchDir dir;
  OpenOptions options;
  options.create_if_missing = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir / "bandai.mocapdb", options));
  std::map<int64_t, const Clip*> by_id;
  int walks = 0;
  for (const Clip& clip : clips) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(clip.motion, ContentHash(clip.bytes)));
    ASSERT_EQ(put.kind, PutKind::kInserted) << clip.path;
    by_id[put.id] = &clip;
    if (clip.motion.labels.at("content") == "walk") ++walks;
  }
  EXPECT_EQ(archive.motion_count(), 174);
  // The files share one joint hierarchy, but the Hips OFFSET (the first frame's position, which
  // the position channels replace) differs between capture sessions: one skeleton row per
  // distinct definition, counted here independently of the archive's canonical text.
  std::set<std::string> distinct;
  for (const Clip& clip : clips) {
    std::ostringstream text;
    text.precision(17);
    for (const Joint& joint : clip.motion.skeleton.joints) {
      text << joint.name << ' ' << joint.parent << ' ' << joint.offset[0] << ' ' << joint.offset[1]
           << ' ' << joint.offset[2] << ' ' << joint.end_site;
      for (ChannelType type : joint.channels) text << ' ' << static_cast<int>(type);
      text << '\n';
    }
    distinct.insert(text.str());
  }
  EXPECT_EQ(distinct.size(), 5u);
  EXPECT_EQ(testing::CountRows(archive.raw_handle(), "skeletons"),
            static_cast<int64_t>(distinct.size()));

  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int64_t> walk_ids, archive.ListIds("content = 'walk'"));
  EXPECT_EQ(static_cast<int>(walk_ids.size()), walks);
  EXPECT_GT(walks, 0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> long_ones,
                               archive.List("frames >= 1000 AND fps = 30"));
  for (const MotionInfo& info : long_ones) EXPECT_GE(info.frame_count, 1000);
  int total_frames = 0;
  for (const Clip& clip : clips) total_frames += clip.motion.frame_count;
  EXPECT_GT(total_frames, 30000);  // "about 36,000 frames in all"

  for (const auto& [id, clip] : by_id) {
    if (id % 25 != 1) continue;  // a spread of clips; every one is too slow under sanitizers
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(id));
    const Motion& original = clip->motion;
    EXPECT_EQ(loaded.name, original.name);
    EXPECT_EQ(loaded.frame_count, original.frame_count);
    EXPECT_EQ(loaded.frame_rate_hz, original.frame_rate_hz);
    ASSERT_EQ(loaded.skeleton.joint_count(), original.skeleton.joint_count());
    for (int j = 0; j < original.skeleton.joint_count(); ++j) {
      EXPECT_EQ(loaded.skeleton.joints[j].name, original.skeleton.joints[j].name);
      EXPECT_EQ(loaded.skeleton.joints[j].offset, original.skeleton.joints[j].offset);
      EXPECT_EQ(loaded.skeleton.joints[j].channels, original.skeleton.joints[j].channels);
    }
    EXPECT_EQ(loaded.positions, original.positions);
    ASSERT_EQ(loaded.channels.size(), original.channels.size());
    for (size_t i = 0; i < original.channels.size(); ++i) {
      // float32 keeps the 6 significant digits the files print.
      ASSERT_NEAR(loaded.channels[i], original.channels[i],
                  1e-6 * std::max(1.0, std::abs(original.channels[i])))
          << clip->path << " value " << i;
    }
    EXPECT_EQ(loaded.labels, original.labels);
  }

  const std::string before = testing::DumpArchive(archive.raw_handle());
  for (const Clip& clip : clips) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(clip.motion, ContentHash(clip.bytes)));
    ASSERT_EQ(put.kind, PutKind::kSkipped) << clip.path;
  }
  EXPECT_EQ(testing::DumpArchive(archive.raw_handle()), before);
}

}  // namespace
}  // namespace mocapdb
