// Tests of the search pipeline (search/search_session.h) on a small generated archive: the demo
// motions (cli/demo_motions.h, 4 contents x 4 styles x 5 takes = 80 motions) imported through the
// archive API with their prepared rows. Checks exact ranks and scores against
// engine::ScoreSequences on the same prepared sequences, filters leaving zero, one or all motions,
// coarse == exact when the candidates cover the archive, stale configurations and reindex, index
// persistence across reopen and after add/remove (fingerprints), a corrupted index blob, partial
// queries, and the error messages. Lives in tests/cli because it uses the CLI's demo generator.
// Every test runs on both backends (a SQLite file and a database on the tests' PostgreSQL
// cluster): the search session does not know which one it reads, and the answers are the same.
#include "search/search_session.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "cli/demo_motions.h"
#include "engine/prepared_codec.h"
#include "engine/scorer.h"
#include "search/configuration.h"
#include "search/sequence_store.h"
#include "storage/archive.h"
#include "tests/testing/demo_archive.h"
#include "tests/testing/run_command.h"
#include "tests/testing/small_rig.h"
#include "tests/testing/status_matchers.h"
#include "tests/testing/test_archive.h"

namespace mocapdb {
namespace {

using testing::IsOk;
using testing::StatusIs;

class QuerySessionTest : public ::testing::TestWithParam<ArchiveKind> {
 protected:
  static void SetUpTestSuite() {
    demo_ = new std::vector<cli::DemoMotion>(cli::MakeDemoMotions(1, 5));
  }
  static void TearDownTestSuite() {
    delete demo_;
    demo_ = nullptr;
  }

  void SetUp() override {
    MOCAPDB_REQUIRE_TEST_ARCHIVE(store_);
    path_ = store_.location();
    testing::DemoArchive archive;
    ASSERT_NO_FATAL_FAILURE(testing::WriteDemoArchive(path_, *demo_, /*with_take=*/true, &archive));
    EXPECT_EQ(archive.config.config, search::DefaultSearchConfig());
    ids_ = archive.ids;
    config_id_ = archive.config.stored.id;
    prepared_ = std::move(archive.prepared);
  }

  Result<search::SearchSession> Open(bool writable = true) {
    OpenOptions options;
    options.read_only = !writable;
    MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open(path_, options));
    search::SessionOptions session;
    session.writable = writable;
    return search::SearchSession::Open(std::move(archive), session);
  }

  // The exhaustive answer computed here with the engine directly.
  std::vector<std::pair<int64_t, double>> Expected(engine::Measure measure, int64_t query, int k) {
    std::vector<std::pair<int64_t, double>> all;
    for (const auto& [id, p] : prepared_) {
      if (id == query) continue;
      const engine::MatchScore s =
          engine::ScoreSequences(measure, engine::SequenceFor(prepared_[query], measure),
                                 engine::SequenceFor(p, measure), engine::ScoreOptions{});
      all.emplace_back(id, s.score);
    }
    std::sort(all.begin(), all.end(), [](const auto& a, const auto& b) {
      return a.second != b.second ? a.second > b.second : a.first < b.first;
    });
    all.resize(std::min<size_t>(all.size(), k));
    return all;
  }

  bool sqlite() const { return GetParam() == ArchiveKind::kSqlite; }

  static std::vector<cli::DemoMotion>* demo_;
  // The archive: a file, or a database on the tests' PostgreSQL cluster (a real server).
  mocapdb::testing::TestArchive store_{GetParam()};
  std::string path_;
  std::map<std::string, int64_t> ids_;
  int64_t config_id_ = 0;
  std::map<int64_t, engine::Prepared> prepared_;
};

std::vector<cli::DemoMotion>* QuerySessionTest::demo_ = nullptr;

// One suite, both backends: the same ranks and scores from a SQLite file and from PostgreSQL.
INSTANTIATE_TEST_SUITE_P(Backends, QuerySessionTest, mocapdb::testing::BothBackends(),
                         mocapdb::testing::BackendName);

TEST_P(QuerySessionTest, ExactRanksAndScoresEqualTheEngineScorer) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  EXPECT_EQ(session.motion_count(), 80);
  EXPECT_EQ(session.missing(), 0);
  EXPECT_EQ(session.pose_dims(), 3 * 21 + 3);  // 21 joints and the root trajectory
  const int64_t query = ids_.at("demo_walk_normal_001");
  for (engine::Measure measure :
       {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
    SCOPED_TRACE(std::string(engine::MeasureName(measure)));
    search::QueryOptions q;
    q.measure = measure;
    q.k = 5;
    q.exact = true;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.QueryStored(query, -1, -1, q));
    EXPECT_FALSE(r.coarse_used());
    EXPECT_EQ(r.coarse_filter, "");
    EXPECT_EQ(r.passed_filter, 79);
    EXPECT_EQ(r.candidates, 79);
    const auto expected = Expected(measure, query, 5);
    ASSERT_EQ(r.hits.size(), 5u);
    for (size_t i = 0; i < 5; ++i) {
      EXPECT_EQ(r.hits[i].motion_id, expected[i].first) << "rank " << i + 1;
      EXPECT_EQ(r.hits[i].score.score, expected[i].second) << "rank " << i + 1;
    }
    // Known nearest neighbours: the other walks.
    for (size_t i = 0; i < 3; ++i) EXPECT_EQ(r.hits[i].labels.at("content"), "walk");
  }
}

// The sequence store reads A-LTK's features alone (a prefix of each version 2 blob): the same
// features as the whole decode and no poses, cached apart from whole motions (a whole Get
// replaces a features entry and serves later features Gets; Cached shows whole ones only). Rows
// rewritten as version 1 blobs (archives written before) give the same features.
TEST_P(QuerySessionTest, SequenceStoreReadsTheFeaturesAlone) {
  using engine::PreparedParts;
  std::vector<int64_t> ids;
  for (const auto& [name, id] : ids_) ids.push_back(id);
  for (const std::uint32_t version : {2u, 1u}) {
    SCOPED_TRACE("version " + std::to_string(version));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    if (version == 1) {
      std::vector<StoredPreparation> rows;
      MOCAPDB_ASSERT_OK_AND_ASSIGN(rows, archive.LoadPreparations(config_id_, nullptr, true));
      for (StoredPreparation& row : rows) {
        row.sequences = engine::EncodePrepared(prepared_.at(row.motion_id), 1);
      }
      ASSERT_THAT(archive.PutPreparations(rows), IsOk());
    }
    search::SequenceStore store(std::move(archive), config_id_, size_t{64} << 20);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto features, store.Get(ids, PreparedParts::kFeatures));
    ASSERT_EQ(features.size(), ids.size());
    for (size_t i = 0; i < ids.size(); ++i) {
      const engine::Prepared& want = prepared_.at(ids[i]);
      ASSERT_EQ(features[i]->features.length(), want.features.length());
      EXPECT_EQ(features[i]->features.features, want.features.features);
      EXPECT_EQ(features[i]->features.frames, want.features.frames);
      EXPECT_EQ(features[i]->features.norms, want.features.norms);
      EXPECT_EQ(features[i]->joints, want.joints);
      EXPECT_TRUE(features[i]->poses.empty());
    }
    EXPECT_EQ(store.Cached(ids[0]), nullptr);
    EXPECT_EQ(store.cached_motions(), ids.size());
    const size_t features_bytes = store.cached_bytes();
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto whole, store.Get({ids[0], ids[1]}));
    ASSERT_EQ(whole[0]->poses.length(), prepared_.at(ids[0]).poses.length());
    EXPECT_EQ(whole[0]->poses.features, prepared_.at(ids[0]).poses.features);
    EXPECT_EQ(whole[1]->features.features, prepared_.at(ids[1]).features.features);
    EXPECT_EQ(store.Cached(ids[0]), whole[0].get());
    EXPECT_EQ(store.cached_motions(), ids.size());
    EXPECT_GT(store.cached_bytes(), features_bytes);
    // Served from the cache: the whole entry for a features Get, a features entry again.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto again, store.Get({ids[0], ids[2]}, PreparedParts::kFeatures));
    EXPECT_EQ(again[0].get(), whole[0].get());
    EXPECT_EQ(again[1].get(), features[2].get());
  }
  // Queries on the version 1 rows: A-LTK's exact answer is the engine's.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  search::QueryOptions options;
  options.k = 5;
  options.exact = true;
  const int64_t query = ids_.at("demo_walk_normal_001");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.QueryStored(query, -1, -1, options));
  const auto expected = Expected(engine::Measure::kAltk, query, 5);
  ASSERT_EQ(r.hits.size(), expected.size());
  for (size_t i = 0; i < expected.size(); ++i) {
    EXPECT_EQ(r.hits[i].motion_id, expected[i].first);
    EXPECT_EQ(r.hits[i].score.score, expected[i].second);
  }
}

TEST_P(QuerySessionTest, FiltersLeavingZeroOneOrAllMotions) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  const int64_t query = ids_.at("demo_squat_big_002");
  search::QueryOptions q;
  q.k = 100;
  q.where = "content = 'nothing'";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult none, session.QueryStored(query, -1, -1, q));
  EXPECT_EQ(none.passed_filter, 0);
  EXPECT_TRUE(none.hits.empty());
  q.where = "name = 'demo_wave_big_001'";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult one, session.QueryStored(query, -1, -1, q));
  ASSERT_EQ(one.hits.size(), 1u);
  EXPECT_EQ(one.hits[0].motion_id, ids_.at("demo_wave_big_001"));
  EXPECT_EQ(one.hits[0].name, "demo_wave_big_001");
  EXPECT_EQ(one.hits[0].labels.at("style"), "big");
  q.where = "";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult all, session.QueryStored(query, -1, -1, q));
  EXPECT_EQ(all.hits.size(), 79u);  // everything but the query motion
  q.where = "style = 'fast'";
  q.k = 3;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult fast, session.QueryStored(query, -1, -1, q));
  EXPECT_EQ(fast.passed_filter, 20);
  for (const search::SearchHit& hit : fast.hits) EXPECT_EQ(hit.labels.at("style"), "fast");
}

TEST_P(QuerySessionTest, CoarseEqualsExactWhenCandidatesCoverTheArchive) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  for (const char* name : {"demo_walk_fast_003", "demo_punch_noisy_005"}) {
    const int64_t query = ids_.at(name);
    search::QueryOptions q;
    q.k = 5;
    q.exact = true;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult exact, session.QueryStored(query, -1, -1, q));
    q.exact = false;
    q.candidates = 80;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult coarse,
                                 session.QueryStored(query, -1, -1, q));
    EXPECT_TRUE(coarse.coarse_used());  // 79 passing > max(4k, 64)
    EXPECT_EQ(coarse.coarse_filter, "coarse index");
    EXPECT_EQ(coarse.candidates, 79);
    ASSERT_EQ(coarse.hits.size(), exact.hits.size());
    for (size_t i = 0; i < exact.hits.size(); ++i) {
      EXPECT_EQ(coarse.hits[i].motion_id, exact.hits[i].motion_id);
      EXPECT_EQ(coarse.hits[i].score.score, exact.hits[i].score.score);
    }
    q.candidates = 10;  // fewer candidates: each hit is still exactly scored
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult few, session.QueryStored(query, -1, -1, q));
    EXPECT_EQ(few.candidates, 10);
    for (const search::SearchHit& hit : few.hits) {
      EXPECT_EQ(hit.score.score,
                engine::ScoreSequences(engine::Measure::kAltk, prepared_[query].features,
                                       prepared_[hit.motion_id].features, {})
                    .score);
    }
  }
}

TEST_P(QuerySessionTest, StaleConfigurationIsRefusedUntilReindexed) {
  int64_t first_config = 0;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    first_config = session.stored_configuration().id;
    search::SearchConfig other = search::DefaultSearchConfig();
    other.prepare.keypoints.keep_fraction = 0.25;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::CurrentConfig set,
                                 search::SetConfiguration(&session.archive(), other));
    EXPECT_NE(set.stored.id, first_config);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  EXPECT_EQ(session.missing(), 80);
  const int64_t query = ids_.at("demo_wave_normal_001");
  EXPECT_THAT(
      session.QueryStored(query, -1, -1, {}).status(),
      StatusIs(StatusCode::kNotSupported,
               "80 of 80 motions have no prepared sequences for the current configuration " +
                   std::to_string(session.stored_configuration().id) + ": run `mocapdb reindex " +
                   ArchiveDisplayName(path_) + "`"));
  int64_t calls = 0;
  search::ReindexOptions reindex;
  reindex.batch = 32;
  reindex.progress = [&](int64_t done, int64_t total) {
    ++calls;
    EXPECT_EQ(total, 80);
    EXPECT_LE(done, total);
  };
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::ReindexReport report, session.Reindex(reindex));
  EXPECT_EQ(report.prepared, 80);
  EXPECT_EQ(report.up_to_date, 0);
  EXPECT_TRUE(report.failures.empty());
  EXPECT_EQ(report.index_points, 80);
  EXPECT_EQ(calls, 3);  // 32 + 32 + 16
  EXPECT_EQ(session.missing(), 0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.QueryStored(query, -1, -1, {}));
  EXPECT_EQ(r.hits.size(), 10u);
  // Old configuration rows are kept (stale) and reused when switching back.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto old_rows,
                               session.archive().LoadPreparations(first_config, nullptr, false));
  EXPECT_EQ(old_rows.size(), 80u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      search::CurrentConfig back,
      search::SetConfiguration(&session.archive(), search::DefaultSearchConfig()));
  EXPECT_EQ(back.stored.id, first_config);
}

TEST_P(QuerySessionTest, IndexPersistsAcrossReopenAndFollowsAddAndRemove) {
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    EXPECT_EQ(session.index_source(), search::IndexSource::kRebuilt);
    EXPECT_EQ(session.index_note(), "no stored index");
  }
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open(/*writable=*/false));
    EXPECT_EQ(session.index_source(), search::IndexSource::kLoaded);
    EXPECT_EQ(session.index().size(), 80);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(auto stored,
                                 session.archive().LoadIndex(session.stored_configuration().id));
    EXPECT_EQ(stored.fingerprint, session.index().Fingerprint());
    EXPECT_EQ(stored.points, 80);
  }
  const int64_t removed = ids_.at("demo_walk_big_002");
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    ASSERT_THAT(archive.Remove({removed}), IsOk());
  }
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    EXPECT_EQ(session.index_source(), search::IndexSource::kUpdated);
    EXPECT_EQ(session.index_note(), "fingerprint differs: 0 added, 1 removed");
    EXPECT_EQ(session.index().size(), 79);
    EXPECT_FALSE(session.index().Contains(removed));
    search::QueryOptions q;
    q.k = 100;
    q.candidates = 100;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r,
                                 session.QueryStored(ids_.at("demo_walk_big_001"), -1, -1, q));
    for (const search::SearchHit& hit : r.hits) EXPECT_NE(hit.motion_id, removed);
    EXPECT_EQ(r.hits.size(), 78u);
    // Add one back (a new id) with its row.
    Motion m = (*demo_)[0].motion;
    m.name = "added";
    m.source = "/elsewhere/added.bvh";
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        search::PreparedForStorage p,
        search::PrepareForStorage(m, session.search_config(), session.stored_configuration().id));
    ASSERT_THAT(session.archive().Put(m, "added-hash", p.row).status(), IsOk());
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  EXPECT_EQ(session.index_source(), search::IndexSource::kUpdated);
  EXPECT_EQ(session.index_note(), "fingerprint differs: 1 added, 0 removed");
  EXPECT_EQ(session.index().size(), 80);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive again, Archive::Open(path_, {}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession reopened,
                               search::SearchSession::Open(std::move(again), {}));
  EXPECT_EQ(reopened.index_source(), search::IndexSource::kLoaded);
}

// A writable session that finds the stored index current writes nothing: before, every query's
// session saved the same bytes again (a write transaction per query; on a server, the whole
// index in the WAL). PRAGMA data_version changes when another connection commits.
TEST_P(QuerySessionTest, AWritableSessionLoadingTheCurrentIndexWritesNothing) {
  if (GetParam() != ArchiveKind::kSqlite) {
    GTEST_SKIP() << "PostgreSQL: tests/cli/postgres_replicas_test.cc watches the row's xmin";
  }
  { MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession built, Open()); }  // saves the index
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  auto data_version = [db] {
    sqlite3_stmt* stmt = nullptr;
    EXPECT_EQ(sqlite3_prepare_v2(db, "PRAGMA data_version", -1, &stmt, nullptr), SQLITE_OK);
    EXPECT_EQ(sqlite3_step(stmt), SQLITE_ROW);
    const int64_t version = sqlite3_column_int64(stmt, 0);
    sqlite3_finalize(stmt);
    return version;
  };
  const int64_t before = data_version();
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    EXPECT_EQ(session.index_source(), search::IndexSource::kLoaded);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r,
                                 session.QueryStored(ids_.at("demo_walk_normal_001"), -1, -1, {}));
    EXPECT_EQ(r.hits.size(), 10u);
  }
  EXPECT_EQ(data_version(), before);
  // The check sees commits: one that changes the index moves it.
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    ASSERT_THAT(archive.Remove({ids_.at("demo_walk_big_002")}), IsOk());
  }
  EXPECT_NE(data_version(), before);
  sqlite3_close(db);
}

TEST_P(QuerySessionTest, CorruptIndexBlobIsRebuiltNotLoaded) {
  StoredIndex stored;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    MOCAPDB_ASSERT_OK_AND_ASSIGN(stored,
                                 session.archive().LoadIndex(session.stored_configuration().id));
    // Same fingerprint (so it looks current), damaged bytes in the middle of the blob.
    stored.data[stored.data.size() / 2] ^= 0x5a;
    ASSERT_THAT(session.archive().SaveIndex(stored), IsOk());
  }
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    EXPECT_EQ(session.index_source(), search::IndexSource::kRebuilt);
    EXPECT_THAT(session.index_note(), ::testing::StartsWith("stored index is corrupt: "));
    EXPECT_EQ(session.index().size(), 80);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r,
                                 session.QueryStored(ids_.at("demo_walk_normal_001"), -1, -1, {}));
    EXPECT_EQ(r.hits.size(), 10u);
    stored.data.resize(10);  // truncated
    ASSERT_THAT(session.archive().SaveIndex(stored), IsOk());
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  EXPECT_EQ(session.index_source(), search::IndexSource::kRebuilt);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession loaded, Open());
  EXPECT_EQ(loaded.index_source(), search::IndexSource::kLoaded);  // the rebuilt one was saved
}

TEST_P(QuerySessionTest, PartialQueryFindsThePieceAtItsFrames) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  const int64_t source = ids_.at("demo_squat_normal_002");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion whole, session.archive().Load(source));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion piece, SliceFrames(whole, 20, 49));
  for (engine::Measure measure : {engine::Measure::kDtw, engine::Measure::kAltk}) {
    SCOPED_TRACE(std::string(engine::MeasureName(measure)));
    search::QueryOptions q;
    q.measure = measure;
    q.partial = true;
    q.k = 3;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.Query(piece, q));
    EXPECT_TRUE(r.coarse_used());  // 80 motions pass: the window index names the candidates
    EXPECT_EQ(r.coarse_filter, "window index");
    ASSERT_FALSE(r.hits.empty());
    EXPECT_EQ(r.hits[0].motion_id, source);
    // DTW within one frame: the piece's first frame has no predecessor for its root velocity
    // (the trajectory feature), so it matches its neighbour as well as itself.
    EXPECT_NEAR(r.hits[0].score.start_frame, 20, measure == engine::Measure::kDtw ? 1 : 2);
    EXPECT_NEAR(r.hits[0].score.end_frame, 49, measure == engine::Measure::kDtw ? 1 : 2);
  }
  // With the sliding window of slide 10 the window starting at 20 is among those tried.
  search::QueryOptions q;
  q.measure = engine::Measure::kDtw;
  q.partial = true;
  q.partial_options.mode = engine::PartialMode::kSlidingWindow;
  q.partial_options.slide = 10;
  q.k = 1;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.Query(piece, q));
  ASSERT_EQ(r.hits.size(), 1u);
  EXPECT_EQ(r.hits[0].motion_id, source);
  EXPECT_EQ(r.hits[0].score.start_frame, 20);
  EXPECT_EQ(r.hits[0].score.end_frame, 49);
  // A query longer than every motion: all are skipped and counted.
  Motion longer = whole;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion twice, SliceFrames(whole, 0, whole.frame_count - 1));
  longer.frame_count = 2 * whole.frame_count;
  longer.positions.resize(longer.frame_count, whole.positions.cols());
  longer.positions << whole.positions, twice.positions;
  longer.channels.insert(longer.channels.end(), whole.channels.begin(), whole.channels.end());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult none, session.Query(longer, q));
  EXPECT_TRUE(none.hits.empty());
  EXPECT_EQ(none.skipped_short, 80);
}

// The window index of partial queries: built by the first partial query that needs it and
// saved, loaded (only the query's scale) by the next session, brought up to date after a removal
// and an addition, rebuilt from damaged parts, and answering as the exhaustive scan does.
TEST_P(QuerySessionTest, WindowIndexPersistsFollowsChangesAndAnswersAsTheScan) {
  const int64_t source = ids_.at("demo_wave_normal_003");
  Motion piece;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    EXPECT_EQ(session.window_index(), nullptr);  // not made before a partial query needs it
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion whole, session.archive().Load(source));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(piece, SliceFrames(whole, 30, 69));  // 40 frames: windows of 32
    search::QueryOptions q;
    q.partial = true;
    q.k = 5;
    q.candidates = 12;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult windowed, session.Query(piece, q));
    ASSERT_NE(session.window_index(), nullptr);
    EXPECT_EQ(session.window_index_source(), search::IndexSource::kRebuilt);
    EXPECT_EQ(session.window_index_note(), "no stored window index");
    EXPECT_EQ(session.window_index()->motions(), 80);
    EXPECT_TRUE(windowed.coarse_used());
    EXPECT_EQ(windowed.coarse_filter, "window index");
    EXPECT_EQ(windowed.candidates, 12);
    ASSERT_EQ(windowed.hits.size(), 5u);
    EXPECT_EQ(windowed.hits[0].motion_id, source);
    EXPECT_NEAR(windowed.hits[0].score.start_frame, 30, 2);
    // The exhaustive scan: every windowed hit has its exact score and segment, and the top 3
    // are the scan's (ranks 4-5 are waves of the same style within 1e-5 of each other).
    q.exact = true;
    q.k = 80;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult exact, session.Query(piece, q));
    EXPECT_FALSE(exact.coarse_used());
    EXPECT_EQ(exact.coarse_filter, "");
    EXPECT_EQ(exact.candidates, 80);
    ASSERT_EQ(exact.hits.size(), 80u);
    std::map<int64_t, engine::MatchScore> by_id;
    for (const search::SearchHit& hit : exact.hits) by_id[hit.motion_id] = hit.score;
    for (size_t i = 0; i < 5; ++i) {
      const engine::MatchScore& e = by_id.at(windowed.hits[i].motion_id);
      EXPECT_EQ(windowed.hits[i].score.score, e.score) << "rank " << i + 1;
      EXPECT_EQ(windowed.hits[i].score.start_frame, e.start_frame) << "rank " << i + 1;
      if (i < 3) {
        EXPECT_EQ(windowed.hits[i].motion_id, exact.hits[i].motion_id) << "rank " << i + 1;
      }
    }
    q.k = 5;
    // A piece shorter than the smallest window (16 rows) scans.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion tiny, SliceFrames(whole, 30, 39));
    q.exact = false;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult scanned, session.Query(tiny, q));
    EXPECT_FALSE(scanned.coarse_used());
    EXPECT_EQ(scanned.coarse_filter, "");
    EXPECT_EQ(scanned.candidates, 80);
  }
  const int64_t config = [&] {
    auto session = Open(false);
    return session->stored_configuration().id;
  }();
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    for (int part = 0; part <= 6; ++part) {
      EXPECT_THAT(archive.LoadWindowIndexPart(config, part).status(), IsOk()) << part;
    }
    EXPECT_THAT(archive.LoadWindowIndexPart(config, 7).status(),
                StatusIs(StatusCode::kNotFound, "no stored window index part 7"));
  }
  search::QueryOptions q;
  q.partial = true;
  q.k = 3;
  q.candidates = 12;
  {
    // Read-only: the stored index is used; only the 40-frame query's scale is read.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open(/*writable=*/false));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.Query(piece, q));
    EXPECT_EQ(session.window_index_source(), search::IndexSource::kLoaded);
    EXPECT_EQ(session.window_index_note(), "");
    EXPECT_TRUE(session.window_index()->ScaleLoaded(1));
    EXPECT_FALSE(session.window_index()->ScaleLoaded(0));
    EXPECT_FALSE(session.window_index()->ScaleLoaded(2));
    ASSERT_FALSE(r.hits.empty());
    EXPECT_EQ(r.hits[0].motion_id, source);
  }
  // Remove the source and add a copy of it under a new id: the update finds the copy.
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, session.archive().Load(source));
    ASSERT_THAT(session.archive().Remove({source}), IsOk());
    m.name = "copy";
    m.source = "/elsewhere/copy.bvh";
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        search::PreparedForStorage p,
        search::PrepareForStorage(m, session.search_config(), session.stored_configuration().id));
    ASSERT_THAT(session.archive().Put(m, "copy-hash", p.row).status(), IsOk());
  }
  int64_t copy = 0;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.Query(piece, q));
    EXPECT_EQ(session.window_index_source(), search::IndexSource::kUpdated);
    EXPECT_EQ(session.window_index_note(), "fingerprint differs: 1 added, 1 removed, 0 changed");
    EXPECT_FALSE(session.window_index()->Contains(source));
    ASSERT_FALSE(r.hits.empty());
    EXPECT_EQ(r.hits[0].name, "copy");
    copy = r.hits[0].motion_id;
  }
  {
    // Saved after the update: the next session loads it as it is.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
    ASSERT_THAT(session.EnsureWindowIndex(), IsOk());
    EXPECT_EQ(session.window_index_source(), search::IndexSource::kLoaded);
    EXPECT_TRUE(session.window_index()->Contains(copy));
    for (int s = 0; s < 6; ++s) EXPECT_TRUE(session.window_index()->ScaleLoaded(s));
    // Damage the stored scale the query reads.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    std::vector<StoredIndex> parts;
    for (int part = 0; part <= 6; ++part) {
      MOCAPDB_ASSERT_OK_AND_ASSIGN(StoredIndex stored, archive.LoadWindowIndexPart(config, part));
      parts.push_back(std::move(stored));
    }
    parts[2].data[parts[2].data.size() / 2] ^= 0x5a;
    ASSERT_THAT(archive.SaveWindowIndex(parts), IsOk());
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r, session.Query(piece, q));
  EXPECT_EQ(session.window_index_source(), search::IndexSource::kRebuilt);
  EXPECT_THAT(session.window_index_note(),
              ::testing::StartsWith("stored window index is corrupt: window index: scale 1: "));
  ASSERT_FALSE(r.hits.empty());
  EXPECT_EQ(r.hits[0].motion_id, copy);
}

TEST_P(QuerySessionTest, ErrorsSayWhatIsWrong) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  const int64_t query = ids_.at("demo_walk_normal_001");
  search::QueryOptions q;
  q.measure = engine::Measure::kAmss;
  EXPECT_THAT(session.QueryStored(query, 5, 5, q).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "query: the query has 1 frame: amss needs at least 2"));
  q = {};
  q.k = 0;
  EXPECT_THAT(session.QueryStored(query, -1, -1, q).status(),
              StatusIs(StatusCode::kInvalidArgument, "query: k must be at least 1, got 0"));
  q = {};
  q.where = "contnt = 'walk'";
  EXPECT_THAT(session.QueryStored(query, -1, -1, q).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       sqlite() ? "--where: no such column: contnt"
                                : "--where: column \"contnt\" does not exist"));
  EXPECT_THAT(session.QueryStored(9999, -1, -1, {}).status(),
              StatusIs(StatusCode::kNotFound, "motion 9999"));
  // A clip with another joint set: 3 joints (a pelvis and its hips, which the root trajectory
  // needs for the heading) instead of the demo rig's 21.
  Motion small;
  small.name = "small";
  small.frame_rate_hz = 30;
  small.frame_count = 10;
  small.skeleton.joints.push_back({"Hips", -1, {0, 0, 0}, {}, false});
  small.skeleton.joints.push_back({"LeftUpLeg", 0, {9, 0, 0}, {}, false});
  small.skeleton.joints.push_back({"RightUpLeg", 0, {-9, 0, 0}, {}, false});
  small.positions = PoseMatrix::Zero(10, 9);
  for (int f = 0; f < 10; ++f) {
    for (int j = 0; j < 3; ++j) small.positions(f, 3 * j + 2) = 2.0f * static_cast<float>(f);
    small.positions(f, 3) = 9;
    small.positions(f, 6) = -9;
  }
  EXPECT_THAT(session.Query(small, {}).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "query: query has 3 joints selected, the archive's configuration uses 21"));
  // How to compare across rigs (issue 19): the same text reaches the CLI, SQL and the page.
  EXPECT_THAT(session.Query(small, {}).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "no stored motion has the query's joint layout; to compare across rigs, "
                       "switch the archive to the canonical configuration ('mocapdb config DB "
                       "--canonical', then 'mocapdb reindex DB')"));
}

// An archive holding two rigs: the 80 demo motions (21 joints) and 6 motions of a 3-joint rig.
// Each rig is searched among its own kind; the other is counted, never compared.
TEST_P(QuerySessionTest, RigsOfAnotherJointLayoutAreSearchedAmongTheirOwn) {
  std::vector<int64_t> small_ids;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::CurrentConfig config,
                                 search::EnsureCurrentConfiguration(&archive, true));
    for (int k = 0; k < 6; ++k) {
      const Motion small = mocapdb::testing::SmallRigMotion(k);
      MOCAPDB_ASSERT_OK_AND_ASSIGN(
          search::PreparedForStorage p,
          search::PrepareForStorage(small, config.config, config.stored.id));
      MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(small, small.name, p.row));
      small_ids.push_back(put.id);
    }
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  EXPECT_EQ(session.motion_count(), 86);
  EXPECT_EQ(session.index().size(), 80);  // the main (largest) layout's persisted index
  search::QueryOptions q;
  q.k = 10;
  for (engine::Measure measure :
       {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
    SCOPED_TRACE(std::string(engine::MeasureName(measure)));
    q.measure = measure;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult small,
                                 session.QueryStored(small_ids[2], -1, -1, q));
    ASSERT_EQ(small.hits.size(), 5u);  // the other small motions only
    for (const search::SearchHit& hit : small.hits) EXPECT_EQ(hit.name.rfind("small_", 0), 0u);
    EXPECT_EQ(small.other_layouts, 80);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult demo,
                                 session.QueryStored(ids_.at("demo_walk_big_001"), -1, -1, q));
    ASSERT_EQ(demo.hits.size(), 10u);
    for (const search::SearchHit& hit : demo.hits) EXPECT_EQ(hit.name.rfind("demo_", 0), 0u);
    EXPECT_EQ(demo.other_layouts, 6);
  }
  q.where = "name LIKE 'small_%' OR name = 'demo_wave_big_001'";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult filtered,
                               session.QueryStored(small_ids[0], -1, -1, q));
  EXPECT_EQ(filtered.hits.size(), 5u);
  EXPECT_EQ(filtered.other_layouts, 1);  // the demo motion passing the filter
  EXPECT_THAT(
      session.CompareStored(small_ids[0], ids_.at("demo_walk_big_001"), engine::Measure::kDtw),
      StatusIs(StatusCode::kInvalidArgument,
               "different joint layouts (12 and 66 values per pose): motions of different "
               "rigs are not comparable"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      engine::MatchScore same,
      session.CompareStored(small_ids[0], small_ids[1], engine::Measure::kDtw));
  EXPECT_LT(same.score, 0);  // DTW: minus the mean distance
}

// The decoded-sequence cache stays within its budget (least recently used dropped first) and
// results do not depend on it.
TEST_P(QuerySessionTest, SequenceCacheStaysWithinItsBudget) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession unbounded, Open());
  OpenOptions read;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, read));
  search::SessionOptions small;
  small.cache_bytes = 200'000;  // a few demo motions
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession bounded,
                               search::SearchSession::Open(std::move(archive), small));
  search::QueryOptions q;
  q.exact = true;
  q.k = 7;
  for (const char* name : {"demo_walk_fast_003", "demo_squat_big_001", "demo_walk_fast_003"}) {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult a,
                                 unbounded.QueryStored(ids_.at(name), -1, -1, q));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult b,
                                 bounded.QueryStored(ids_.at(name), -1, -1, q));
    ASSERT_EQ(a.hits.size(), b.hits.size());
    for (size_t i = 0; i < a.hits.size(); ++i) {
      EXPECT_EQ(a.hits[i].motion_id, b.hits[i].motion_id);
      EXPECT_EQ(a.hits[i].score.score, b.hits[i].score.score);
    }
    EXPECT_LE(bounded.cached_bytes(), small.cache_bytes);
    EXPECT_GT(bounded.cached_motions(), 0u);
    EXPECT_LT(bounded.cached_motions(), 80u);
    EXPECT_EQ(unbounded.cached_motions(), 80u);  // every motion was scored once
  }
  search::SessionOptions none;
  none.cache_bytes = 0;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive again, Archive::Open(path_, read));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession empty,
                               search::SearchSession::Open(std::move(again), none));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult r,
                               empty.QueryStored(ids_.at("demo_wave_big_002"), -1, -1, q));
  EXPECT_EQ(r.hits.size(), 7u);
  EXPECT_EQ(empty.cached_motions(), 0u);
  EXPECT_EQ(empty.cached_bytes(), 0u);
}

// The AMSS sketches kept between queries stay within SessionOptions::amss_sketch_bytes (the
// ones beyond it are made for the query and dropped), and the answers do not depend on it:
// whole-motion and partial AMSS queries through both estimates.
TEST_P(QuerySessionTest, AmssSketchesStayWithinTheirBudget) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession unbounded, Open());
  search::QueryOptions whole;
  whole.measure = engine::Measure::kAmss;
  whole.k = 5;
  whole.candidates = 20;
  search::QueryOptions partial = whole;
  partial.partial = true;
  partial.candidates = 16;
  const int64_t query = ids_.at("demo_punch_noisy_005");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult a, unbounded.QueryStored(query, -1, -1, whole));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult pa,
                               unbounded.QueryStored(query, 10, 40, partial));
  ASSERT_EQ(unbounded.amss_sketches(), 79u);  // every motion but the query
  const size_t all_bytes = unbounded.amss_sketch_bytes();
  for (size_t budget : {all_bytes / 8, size_t{0}}) {
    SCOPED_TRACE(budget);
    OpenOptions read;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, read));
    search::SessionOptions small;
    small.amss_sketch_bytes = budget;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession bounded,
                                 search::SearchSession::Open(std::move(archive), small));
    for (int round = 0; round < 2; ++round) {  // the second round reuses what was kept
      MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult b,
                                   bounded.QueryStored(query, -1, -1, whole));
      MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult pb,
                                   bounded.QueryStored(query, 10, 40, partial));
      EXPECT_EQ(b.coarse_filter, "banded AMSS estimate");
      EXPECT_EQ(pb.coarse_filter, "subsequence AMSS estimate");
      for (const auto& [x, y] : {std::pair{&a, &b}, std::pair{&pa, &pb}}) {
        ASSERT_EQ(x->hits.size(), y->hits.size());
        for (size_t i = 0; i < x->hits.size(); ++i) {
          EXPECT_EQ(x->hits[i].motion_id, y->hits[i].motion_id) << "rank " << i + 1;
          EXPECT_EQ(x->hits[i].score.score, y->hits[i].score.score) << "rank " << i + 1;
          EXPECT_EQ(x->hits[i].score.start_frame, y->hits[i].score.start_frame);
        }
      }
      EXPECT_LE(bounded.amss_sketch_bytes(), budget);
      if (budget == 0) {
        EXPECT_EQ(bounded.amss_sketches(), 0u);
      } else {
        EXPECT_GT(bounded.amss_sketches(), 0u);
        EXPECT_LT(bounded.amss_sketches(), 79u);
      }
    }
  }
}

// AMSS queries choose their candidates by the banded AMSS estimate of every passing motion
// (not by the pose summary): with a quarter of the archive as candidates the answer is the
// exhaustive one, every score is exact, the other measures still use the summary index, and
// a filter restricts the estimate's pool.
TEST_P(QuerySessionTest, AmssCandidatesByTheBandedEstimateKeepTheExactTopK) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  EXPECT_EQ(session.amss_sketches(), 0u);
  for (const char* name :
       {"demo_walk_fast_003", "demo_punch_noisy_005", "demo_squat_big_002", "demo_wave_big_001"}) {
    SCOPED_TRACE(name);
    const int64_t query = ids_.at(name);
    search::QueryOptions q;
    q.measure = engine::Measure::kAmss;
    q.k = 5;
    q.candidates = 20;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult coarse,
                                 session.QueryStored(query, -1, -1, q));
    EXPECT_TRUE(coarse.coarse_used());
    EXPECT_EQ(coarse.coarse_filter, "banded AMSS estimate");
    EXPECT_EQ(coarse.candidates, 20);
    const auto expected = Expected(engine::Measure::kAmss, query, 5);
    ASSERT_EQ(coarse.hits.size(), expected.size());
    for (size_t i = 0; i < expected.size(); ++i) {
      EXPECT_EQ(coarse.hits[i].motion_id, expected[i].first) << "rank " << i + 1;
      EXPECT_EQ(coarse.hits[i].score.score, expected[i].second) << "rank " << i + 1;
    }
  }
  EXPECT_EQ(session.amss_sketches(), 80u);  // every motion once, kept for the next queries
  EXPECT_GT(session.amss_sketch_bytes(), 0u);
  // As many candidates as passing motions: all of them, without estimating.
  search::QueryOptions all;
  all.measure = engine::Measure::kAmss;
  all.candidates = 79;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult every,
                               session.QueryStored(ids_.at("demo_walk_fast_003"), -1, -1, all));
  EXPECT_FALSE(every.coarse_used());
  EXPECT_EQ(every.coarse_filter, "");
  EXPECT_EQ(every.candidates, 79);
  // With one candidate, the estimate's best is the only motion scored (not the summary's).
  search::QueryOptions one;
  one.measure = engine::Measure::kAmss;
  one.k = 1;
  one.candidates = 1;
  const int64_t query = ids_.at("demo_walk_normal_001");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult top, session.QueryStored(query, -1, -1, one));
  ASSERT_EQ(top.hits.size(), 1u);
  EXPECT_EQ(top.candidates, 1);
  EXPECT_EQ(top.hits[0].labels.at("content"), "walk");
  // A filter: only passing motions are estimated and returned.
  one.where = "name != '" + top.hits[0].name + "'";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult others,
                               session.QueryStored(query, -1, -1, one));
  EXPECT_EQ(others.passed_filter, 78);
  EXPECT_TRUE(others.coarse_used());
  EXPECT_EQ(others.coarse_filter, "banded AMSS estimate");
  EXPECT_EQ(others.candidates, 1);
  ASSERT_EQ(others.hits.size(), 1u);
  EXPECT_NE(others.hits[0].motion_id, top.hits[0].motion_id);
}

// Partial AMSS queries choose their candidates by the subsequence AMSS estimate on the sketches
// of every passing motion (not by the window index, which A-LTK and DTW keep): 80 motions pass
// (more than the all-motions limit of 64 for k = 5), 16 candidates are scored exactly, and the
// top 5 is the exhaustive scan's, ids, scores and segments. (When this test was written the
// window index with the same 16 candidates missed ranks 3-5 of several of these pieces, and the
// estimate with 10-14 candidates missed rank 5 of one.) The window index is still there on
// request.
TEST_P(QuerySessionTest, PartialAmssCandidatesByTheSubsequenceEstimateKeepTheExactTopK) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Open());
  const auto partial_amss = [](int k, int candidates) {
    search::QueryOptions q;
    q.measure = engine::Measure::kAmss;
    q.partial = true;
    q.k = k;
    q.candidates = candidates;
    return q;
  };
  const std::pair<const char*, int> pieces[] = {{"demo_squat_normal_002", 20},
                                                {"demo_walk_fast_003", 5},
                                                {"demo_punch_noisy_005", 30},
                                                {"demo_wave_big_001", 10}};
  for (const auto& [name, first] : pieces) {
    SCOPED_TRACE(name);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion whole, session.archive().Load(ids_.at(name)));
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion piece, SliceFrames(whole, first, first + 29));
    search::QueryOptions q = partial_amss(5, 16);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult coarse, session.Query(piece, q));
    EXPECT_TRUE(coarse.coarse_used());
    EXPECT_EQ(coarse.coarse_filter, "subsequence AMSS estimate");
    EXPECT_EQ(coarse.passed_filter, 80);
    EXPECT_EQ(coarse.candidates, 16);
    q.exact = true;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult exact, session.Query(piece, q));
    EXPECT_FALSE(exact.coarse_used());
    EXPECT_EQ(exact.coarse_filter, "");
    EXPECT_EQ(exact.candidates + exact.skipped_short, 80);
    EXPECT_EQ(coarse.skipped_short, exact.skipped_short);
    ASSERT_EQ(coarse.hits.size(), exact.hits.size());
    ASSERT_EQ(exact.hits.size(), 5u);
    EXPECT_EQ(exact.hits[0].motion_id, ids_.at(name));  // the piece's own motion
    for (size_t i = 0; i < exact.hits.size(); ++i) {
      EXPECT_EQ(coarse.hits[i].motion_id, exact.hits[i].motion_id) << "rank " << i + 1;
      EXPECT_EQ(coarse.hits[i].score.score, exact.hits[i].score.score) << "rank " << i + 1;
      EXPECT_EQ(coarse.hits[i].score.start_frame, exact.hits[i].score.start_frame);
    }
    // The window index on request (kept for comparison), and for A-LTK as before.
    q.exact = false;
    q.partial_amss_filter = search::PartialAmssFilter::kWindowIndex;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult windowed, session.Query(piece, q));
    EXPECT_EQ(windowed.coarse_filter, "window index");
    q.partial_amss_filter = search::PartialAmssFilter::kSubsequenceEstimate;
    q.measure = engine::Measure::kAltk;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult altk, session.Query(piece, q));
    EXPECT_EQ(altk.coarse_filter, "window index");
  }
  EXPECT_EQ(session.amss_sketches(), 80u);  // every motion once, kept for the next queries
  // With one candidate the estimate's best is the piece's own motion; a filter restricts the pool.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion whole, session.archive().Load(ids_.at("demo_squat_big_002")));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion piece, SliceFrames(whole, 10, 39));
  search::QueryOptions one = partial_amss(1, 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult top, session.Query(piece, one));
  ASSERT_EQ(top.hits.size(), 1u);
  EXPECT_EQ(top.candidates, 1);
  EXPECT_EQ(top.hits[0].motion_id, ids_.at("demo_squat_big_002"));
  one.where = "name != 'demo_squat_big_002'";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult others, session.Query(piece, one));
  EXPECT_EQ(others.passed_filter, 79);
  EXPECT_EQ(others.coarse_filter, "subsequence AMSS estimate");
  ASSERT_EQ(others.hits.size(), 1u);
  EXPECT_NE(others.hits[0].motion_id, ids_.at("demo_squat_big_002"));
}

// Joint rotation columns only for rigs that have rotation channels: a marker set of the same
// joints is prepared without them and searched among its own layout.
TEST(PreparationForTest, RotationColumnsOnlyForRigsWithRotationChannels) {
  const std::vector<cli::DemoMotion> demo = cli::MakeDemoMotions(1, 1);
  const Skeleton& rig = demo[0].motion.skeleton;
  engine::PrepareOptions options = search::DefaultSearchConfig().prepare;
  options.rotation_weight = 10;
  const search::MotionPreparation with = search::PreparationFor(rig, options);
  EXPECT_EQ(with.options.rotation_weight, 10);
  EXPECT_EQ(with.comparison.find("no joint rotations"), std::string::npos) << with.comparison;
  Skeleton markers = rig;
  for (auto& joint : markers.joints) joint.channels.clear();
  const search::MotionPreparation without = search::PreparationFor(markers, options);
  EXPECT_EQ(without.options.rotation_weight, 0);
  EXPECT_THAT(without.comparison, ::testing::EndsWith(", no joint rotations"));
  // Off by default: nothing said.
  const search::MotionPreparation plain =
      search::PreparationFor(markers, search::DefaultSearchConfig().prepare);
  EXPECT_EQ(plain.comparison.find("rotations"), std::string::npos) << plain.comparison;
}

TEST(DefaultCandidatesTest, GrowsWithTheSquareRootOfTheArchive) {
  EXPECT_EQ(search::DefaultCandidates(10, 174), 100);   // the floor
  EXPECT_EQ(search::DefaultCandidates(10, 1000), 100);  // 2.5 sqrt(1000) = 79.1
  EXPECT_EQ(search::DefaultCandidates(10, 10000), 250);
  EXPECT_EQ(search::DefaultCandidates(10, 100000), 791);  // 790.6, rounded up
  EXPECT_EQ(search::DefaultCandidates(50, 1000), 500);    // 10 per result
  EXPECT_EQ(search::DefaultCandidates(1, 0), 100);
  // Partial queries take twice as many from the window index.
  EXPECT_EQ(search::DefaultPartialCandidates(10, 1000), 200);
  EXPECT_EQ(search::DefaultPartialCandidates(10, 100000), 1582);
}

}  // namespace
}  // namespace mocapdb
