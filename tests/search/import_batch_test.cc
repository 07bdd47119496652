// Tests of search/import_batch.h (issue 24: one bad file must never end a batch): a batch of
// seeded mutants of the real C3D, TRC and BVH files of ../shared/data with good files between
// them imports every good file and names every bad one (on both backends), and no file fails by an
// exception (that would be a defect the catch-all hid); a worker that throws mid-batch fails its
// file alone; Gait.trc is stored without its dead markers; a file of several animations is stored
// as several motions, none of them when one fails (issue 19).
#include "search/import_batch.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "fuzz/mutations.h"
#include "importers/motion_files.h"
#include "search/search_session.h"
#include "tests/testing/multi_animation.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_archive.h"

namespace mocapdb::search {
namespace {

namespace fs = std::filesystem;
using ::mocapdb::testing::StatusIs;
using ::mocapdb::testing::TempDir;
using ::testing::HasSubstr;

const fs::path kData = MOCAPDB_SHARED_DATA;

void Write(const fs::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary);
  out << bytes;
}

struct Batch {
  Archive archive;
  CurrentConfig config;
};

Batch OpenBatch(const std::string& location) {
  OpenOptions open;
  open.create_if_missing = true;
  Result<Archive> archive = Archive::Open(location, open);
  EXPECT_TRUE(archive.ok()) << archive.status().message();
  Result<CurrentConfig> config = EnsureCurrentConfiguration(&*archive, true);
  EXPECT_TRUE(config.ok()) << config.status().message();
  return {std::move(archive).value(), std::move(config).value()};
}

// Each test on both backends: the archive is a SQLite file or a database on the tests'
// PostgreSQL cluster (a real server); each good file's import is its own transaction there too.
class ImportBatchTest : public ::testing::TestWithParam<ArchiveKind> {
 protected:
  void SetUp() override { MOCAPDB_REQUIRE_TEST_ARCHIVE(store_); }
  ::mocapdb::testing::TestArchive store_{GetParam()};
};

INSTANTIATE_TEST_SUITE_P(Backends, ImportBatchTest, ::mocapdb::testing::BothBackends(),
                         ::mocapdb::testing::BackendName);

TEST_P(ImportBatchTest, MutatedFilesBetweenGoodOnes) {
  const fs::path c3d = kData / "samples/c3d/C3DSamples";
  const fs::path bandai = kData / "bandai-namco-1/data";
  MOCAPDB_REQUIRE_SHARED_DATA(c3d);
  MOCAPDB_REQUIRE_SHARED_DATA(bandai);
  std::vector<fs::path> originals;
  for (const auto& e : fs::recursive_directory_iterator(c3d)) {
    if (e.path().extension() == ".c3d" && fs::file_size(e.path()) > 1024) {
      originals.push_back(e.path());
    }
  }
  std::sort(originals.begin(), originals.end());
  originals.push_back(kData / "samples/c3d/TRCSamples/MOTEK/T.trc");
  originals.push_back(bandai / "dataset-1_walk_active_001.bvh");
  std::vector<fs::path> good_sources;
  for (const char* name : {"dataset-1_bow_active_001", "dataset-1_run_active_001",
                           "dataset-1_dash_sad_001", "dataset-1_kick_normal_001"}) {
    good_sources.push_back(bandai / (std::string(name) + ".bvh"));
  }

  TempDir dir;
  std::vector<fs::path> files;
  std::set<fs::path> good;
  uint64_t seed = 1;
  for (const fs::path& original : originals) {
    const Result<std::string> bytes = ReadFileBytes(original);
    ASSERT_TRUE(bytes.ok()) << bytes.status().message();
    for (int k = 0; k < 4; ++k, ++seed) {
      std::string what;
      const std::string mutant = fuzz::Mutate(*bytes, seed, &what);
      const fs::path path = dir.path() / (std::to_string(files.size()) + "_" +
                                          original.stem().string() + original.extension().string());
      Write(path, mutant);
      files.push_back(path);
      // A good file between every few bad ones.
      if (seed % 3 == 0) {
        const fs::path source = good_sources[(seed / 3) % good_sources.size()];
        const fs::path copy =
            dir.path() / (std::to_string(files.size()) + "_good_" + source.filename().string());
        fs::copy_file(source, copy);
        files.push_back(copy);
        good.insert(copy);
      }
    }
  }
  Batch batch = OpenBatch(store_.location());
  ImportBatchOptions options;
  options.jobs = 2;
  size_t calls = 0;
  const std::vector<ImportedFile> outcomes = ImportFiles(
      &batch.archive, batch.config, files, options, [&](size_t i, const ImportedFile& file) {
        EXPECT_EQ(i, calls++);  // in input order
        EXPECT_EQ(file.path, files[i]);
      });
  ASSERT_EQ(outcomes.size(), files.size());
  EXPECT_EQ(calls, files.size());
  int stored = 0;
  int failed = 0;
  std::set<int64_t> ids;
  for (size_t i = 0; i < outcomes.size(); ++i) {
    const ImportedFile& file = outcomes[i];
    SCOPED_TRACE(file.path.filename().string());
    if (good.count(file.path) > 0) {
      EXPECT_TRUE(file.status.ok()) << file.status.message();
    }
    if (file.status.ok()) {
      ++stored;
      if (file.kind != PutKind::kSkipped) ids.insert(file.motion_id);
    } else {
      ++failed;
      EXPECT_THAT(std::string(file.status.message()), HasSubstr(file.path.string()));
      EXPECT_THAT(std::string(file.status.message()), ::testing::Not(HasSubstr("unexpected")));
    }
  }
  // Most mutants break the file; a few (a changed label, a trailing truncation inside padding)
  // leave a readable one.
  EXPECT_GT(failed, static_cast<int>(files.size() / 4));
  EXPECT_GT(stored, static_cast<int>(good.size()));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int64_t count, batch.archive.MotionCount());
  EXPECT_EQ(count, static_cast<int64_t>(ids.size()));
  // The archive answers queries afterwards.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(SearchSession session,
                               SearchSession::Open(std::move(batch.archive), {}));
  const int64_t walk_copy =
      outcomes[std::distance(files.begin(), std::find(files.begin(), files.end(), *good.begin()))]
          .motion_id;
  QueryOptions query;
  query.k = 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(SearchResult result, session.QueryStored(walk_copy, -1, -1, query));
  EXPECT_FALSE(result.hits.empty());
}

TEST_P(ImportBatchTest, WorkerThatThrowsFailsItsFileAlone) {
  const fs::path bandai = kData / "bandai-namco-1/data";
  MOCAPDB_REQUIRE_SHARED_DATA(bandai);
  std::vector<fs::path> files;
  for (const char* name :
       {"dataset-1_bow_active_001", "dataset-1_run_active_001", "dataset-1_dash_sad_001",
        "dataset-1_kick_normal_001", "dataset-1_walk_active_001"}) {
    files.push_back(bandai / (std::string(name) + ".bvh"));
  }
  Batch batch = OpenBatch(store_.location());
  ImportBatchOptions options;
  options.jobs = 2;
  options.before_parse = [](size_t i) {
    if (i == 1) throw std::runtime_error("injected fault");
    if (i == 3) throw 42;  // not even a std::exception
  };
  const std::vector<ImportedFile> outcomes =
      ImportFiles(&batch.archive, batch.config, files, options, {});
  ASSERT_EQ(outcomes.size(), 5u);
  EXPECT_THAT(
      outcomes[1].status,
      StatusIs(StatusCode::kInternal, files[1].string() + ": unexpected error: injected fault"));
  EXPECT_THAT(
      outcomes[3].status,
      StatusIs(StatusCode::kInternal, files[3].string() + ": unexpected error: unknown exception"));
  for (size_t i : {0u, 2u, 4u}) {
    EXPECT_TRUE(outcomes[i].status.ok()) << outcomes[i].status.message();
    EXPECT_EQ(outcomes[i].kind, PutKind::kInserted);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int64_t count, batch.archive.MotionCount());
  EXPECT_EQ(count, 3);
}

TEST_P(ImportBatchTest, GaitTrcIsStoredWithoutItsDeadMarkers) {
  const fs::path gait = kData / "samples/c3d/TRCSamples/Gait.trc";
  MOCAPDB_REQUIRE_SHARED_DATA(gait);
  Batch batch = OpenBatch(store_.location());
  ImportBatchOptions options;
  const std::vector<ImportedFile> outcomes =
      ImportFiles(&batch.archive, batch.config, {gait}, options, {});
  ASSERT_EQ(outcomes.size(), 1u);
  ASSERT_TRUE(outcomes[0].status.ok()) << outcomes[0].status.message();
  ASSERT_EQ(outcomes[0].warnings.size(), 1u);
  EXPECT_EQ(outcomes[0].warnings[0],
            gait.string() +
                ": left out 13 of 105 joints with no valid frame: marker_35, marker_38, "
                "marker_39, marker_44, marker_49, marker_54, marker_55, marker_59, ...");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(SearchSession session,
                               SearchSession::Open(std::move(batch.archive), {}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto prepared, session.StoredSequences(outcomes[0].motion_id));
  EXPECT_EQ(prepared->joints.size(), 92u);
  EXPECT_EQ(prepared->poses.dims(), 3 * 92);
}

// Frames [first, first + got.frame_count) of `bvh` against `got` joint by joint (same names): the
// largest coordinate difference over the body height of the first frame.
double WorstOverHeight(const Motion& got, const Motion& bvh, int first) {
  double lo = 1e30, hi = -1e30, worst = 0;
  for (int j = 0; j < bvh.joint_count(); ++j) {
    lo = std::min<double>(lo, bvh.positions(0, 3 * j + 1));
    hi = std::max<double>(hi, bvh.positions(0, 3 * j + 1));
  }
  int matched = 0;
  for (int j = 0; j < got.joint_count(); ++j) {
    const int b = bvh.skeleton.FindJoint(got.skeleton.joints[j].name);
    if (b < 0) continue;
    ++matched;
    for (int f = 0; f < got.frame_count; ++f) {
      for (int a = 0; a < 3; ++a) {
        worst = std::max<double>(
            worst, std::abs(got.positions(f, 3 * j + a) - bvh.positions(first + f, 3 * b + a)));
      }
    }
  }
  return matched >= 20 ? worst / (hi - lo) : 1e30;
}

// A glTF of two animations (frames 0-69 and 70-145 of a real clip, written by assimp and
// merged: tests/testing/multi_animation.h) is stored as two motions named "<stem>#<animation>",
// each with the labels of the file name and the tags, at the clip's positions within 1e-4 of
// the body height; the same file again is skipped motion by motion.
TEST_P(ImportBatchTest, SeveralAnimationsOfOneFileAreStoredAsSeveralMotions) {
  const fs::path clip = kData / "bandai-namco-1/data/dataset-1_walk_active_001.bvh";
  MOCAPDB_REQUIRE_SHARED_DATA(clip);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion bvh, ReadMotionFile(clip));
  TempDir dir;
  const fs::path file = dir.path() / "dataset-1_walk_active_001.gltf";
  ASSERT_THAT(
      ::mocapdb::testing::WriteMultiAnimationGltf(bvh, {{"Start", 0, 69}, {"End", 70, 145}}, file),
      ::mocapdb::testing::IsOk());
  const fs::path bow = kData / "bandai-namco-1/data/dataset-1_bow_active_001.bvh";
  Batch batch = OpenBatch(store_.location());
  ImportBatchOptions options;
  options.jobs = 2;
  options.labels_pattern = "{dataset}_{content}_{style}_{take}";
  options.tags = {{"session", "s1"}};
  std::vector<size_t> calls;
  const std::vector<ImportedFile> outcomes =
      ImportFiles(&batch.archive, batch.config, {file, bow}, options,
                  [&](size_t i, const ImportedFile&) { calls.push_back(i); });
  EXPECT_EQ(calls, (std::vector<size_t>{0, 0, 1}));
  ASSERT_EQ(outcomes.size(), 3u);
  const char* animations[] = {"Start", "End"};
  const int firsts[] = {0, 70}, frames[] = {70, 76};
  for (int k = 0; k < 2; ++k) {
    const ImportedFile& got = outcomes[k];
    SCOPED_TRACE(animations[k]);
    ASSERT_TRUE(got.status.ok()) << got.status.message();
    EXPECT_EQ(got.kind, PutKind::kInserted);
    EXPECT_EQ(got.path, file);
    EXPECT_EQ(got.file, 0u);
    EXPECT_EQ(got.animation, animations[k]);
    EXPECT_EQ(got.name, std::string("dataset-1_walk_active_001#") + animations[k]);
    EXPECT_EQ(got.format, "gltf");
    EXPECT_EQ(got.frames, frames[k]);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion stored, batch.archive.Load(got.motion_id));
    EXPECT_EQ(stored.name, got.name);
    EXPECT_EQ(stored.source, fs::weakly_canonical(file).string() + "#" + animations[k]);
    EXPECT_EQ(stored.frame_count, frames[k]);
    EXPECT_EQ(stored.frame_rate_hz, bvh.frame_rate_hz);
    EXPECT_EQ(stored.labels, (Labels{{"dataset", "dataset-1"},
                                     {"content", "walk"},
                                     {"style", "active"},
                                     {"take", "001"},
                                     {"session", "s1"}}));
    EXPECT_LT(WorstOverHeight(stored, bvh, firsts[k]), 1e-4);
  }
  EXPECT_NE(outcomes[0].motion_id, outcomes[1].motion_id);
  EXPECT_TRUE(outcomes[2].status.ok()) << outcomes[2].status.message();
  EXPECT_EQ(outcomes[2].animation, "");
  EXPECT_EQ(outcomes[2].file, 1u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int64_t count, batch.archive.MotionCount());
  EXPECT_EQ(count, 3);

  const std::vector<ImportedFile> again =
      ImportFiles(&batch.archive, batch.config, {file}, options, {});
  ASSERT_EQ(again.size(), 2u);
  for (int k = 0; k < 2; ++k) {
    EXPECT_EQ(again[k].kind, PutKind::kSkipped);
    EXPECT_EQ(again[k].motion_id, outcomes[k].motion_id);
  }
  // One animation chosen (`import --animation End`) is the same motion: skipped.
  options.parse.animation = "End";
  const std::vector<ImportedFile> one =
      ImportFiles(&batch.archive, batch.config, {file}, options, {});
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0].animation, "End");
  EXPECT_EQ(one[0].kind, PutKind::kSkipped);
  EXPECT_EQ(one[0].motion_id, outcomes[1].motion_id);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(count, batch.archive.MotionCount());
  EXPECT_EQ(count, 3);
}

// None or all: when the second animation's store fails, nothing of the file is stored (the first
// animation was not stored either), and the file has one failed outcome naming
// "<path>#<animation>"; the next file is stored.
TEST_P(ImportBatchTest, AFailedAnimationStoresNoneOfItsFile) {
  const fs::path clip = kData / "bandai-namco-1/data/dataset-1_walk_active_001.bvh";
  MOCAPDB_REQUIRE_SHARED_DATA(clip);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion bvh, ReadMotionFile(clip));
  TempDir dir;
  const fs::path file = dir.path() / "two.gltf";
  ASSERT_THAT(
      ::mocapdb::testing::WriteMultiAnimationGltf(bvh, {{"Start", 0, 49}, {"End", 50, 99}}, file),
      ::mocapdb::testing::IsOk());
  Batch batch = OpenBatch(store_.location());
  ImportBatchOptions options;
  options.before_store = [](size_t i, size_t k) {
    if (i == 0 && k == 1) throw std::runtime_error("injected store fault");
  };
  const std::vector<ImportedFile> outcomes =
      ImportFiles(&batch.archive, batch.config, {file, clip}, options, {});
  ASSERT_EQ(outcomes.size(), 2u);
  EXPECT_THAT(outcomes[0].status,
              StatusIs(StatusCode::kInternal,
                       file.string() + "#End: unexpected error: injected store fault"));
  EXPECT_EQ(outcomes[0].animation, "");
  EXPECT_TRUE(outcomes[1].status.ok()) << outcomes[1].status.message();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(int64_t count, batch.archive.MotionCount());
  EXPECT_EQ(count, 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto listed, batch.archive.List());
  ASSERT_EQ(listed.size(), 1u);
  EXPECT_EQ(listed[0].name, "dataset-1_walk_active_001");
}

}  // namespace
}  // namespace mocapdb::search
