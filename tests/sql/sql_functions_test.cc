// Tests of the SQL surface (sql/sqlite_functions.h) through the SQLite C API, on the demo archive
// (cli/demo_motions.h: 4 contents x 4 styles x 3 takes, imported with their prepared rows):
// similarity() equals the engine's score on the stored sequences, similar() equals
// SearchSession's query for every measure, whole and partial, by id, name and file, with the
// filter and with the arguments as named hidden columns; label()/labels(); NULL and wrong-type
// arguments, unusable constraints and a database that is not a file give SQL errors; a motion
// added by another connection is seen by the next statement.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sqlite3.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "cli/demo_motions.h"
#include "engine/partial.h"
#include "engine/prepared_codec.h"
#include "engine/scorer.h"
#include "importers/bvh_writer.h"
#include "search/configuration.h"
#include "search/search_session.h"
#include "sql/sqlite_functions.h"
#include "storage/archive.h"
#include "tests/testing/demo_archive.h"
#include "tests/testing/run_command.h"
#include "tests/testing/small_rig.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::HasSubstr;

// One SQL value as read back: the type and a text form.
struct Cell {
  int type = SQLITE_NULL;
  int64_t integer = 0;
  double real = 0;
  std::string text;
};
using Rows = std::vector<std::vector<Cell>>;

class SqlFunctionsTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    demo_ = new std::vector<cli::DemoMotion>(cli::MakeDemoMotions(1, 3));
  }
  static void TearDownTestSuite() {
    delete demo_;
    demo_ = nullptr;
  }

  void SetUp() override {
    path_ = dir_ / "demo.mocapdb";
    testing::DemoArchive archive;
    ASSERT_NO_FATAL_FAILURE(
        testing::WriteDemoArchive(path_, *demo_, /*with_take=*/false, &archive));
    config_ = archive.config;
    ids_ = archive.ids;
    prepared_ = std::move(archive.prepared);
    ASSERT_EQ(sqlite3_open_v2(path_.c_str(), &db_, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
    ASSERT_THAT(sql::RegisterSqlFunctions(db_), testing::IsOk());
  }
  void TearDown() override { sqlite3_close(db_); }

  // Runs one statement; on an SQL error returns no rows and sets error_.
  Rows Query(const std::string& sql) {
    error_.clear();
    Rows rows;
    sqlite3_stmt* stmt = nullptr;
    if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &stmt, nullptr) != SQLITE_OK) {
      error_ = sqlite3_errmsg(db_);
      return rows;
    }
    int rc;
    while ((rc = sqlite3_step(stmt)) == SQLITE_ROW) {
      std::vector<Cell> row(sqlite3_column_count(stmt));
      for (size_t c = 0; c < row.size(); ++c) {
        row[c].type = sqlite3_column_type(stmt, c);
        row[c].integer = sqlite3_column_int64(stmt, c);
        row[c].real = sqlite3_column_double(stmt, c);
        if (row[c].type != SQLITE_NULL) {
          row[c].text = reinterpret_cast<const char*>(sqlite3_column_text(stmt, c));
        }
      }
      rows.push_back(std::move(row));
    }
    if (rc != SQLITE_DONE) {
      error_ = sqlite3_errmsg(db_);
      rows.clear();
    }
    sqlite3_finalize(stmt);
    return rows;
  }

  Result<search::SearchSession> Session() { return testing::OpenReadOnlySession(path_); }

  int64_t Id(const std::string& name) const { return ids_.at(name); }

  static std::vector<cli::DemoMotion>* demo_;
  mocapdb::testing::TempDir dir_;
  std::filesystem::path path_;
  search::CurrentConfig config_;
  std::map<std::string, int64_t> ids_;
  std::map<int64_t, engine::Prepared> prepared_;
  sqlite3* db_ = nullptr;
  std::string error_;
};

std::vector<cli::DemoMotion>* SqlFunctionsTest::demo_ = nullptr;

TEST_F(SqlFunctionsTest, SimilarityEqualsTheEngineOnStoredSequences) {
  const int64_t a = Id("demo_walk_normal_001"), b = Id("demo_walk_fast_002");
  for (engine::Measure measure :
       {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
    const std::string name(engine::MeasureName(measure));
    SCOPED_TRACE(name);
    const double expected =
        engine::ScoreSequences(measure, engine::SequenceFor(prepared_[a], measure),
                               engine::SequenceFor(prepared_[b], measure), {})
            .score;
    Rows rows = Query("SELECT similarity(" + std::to_string(a) + ", " + std::to_string(b) + ", '" +
                      name + "')");
    ASSERT_EQ(rows.size(), 1u) << error_;
    EXPECT_EQ(rows[0][0].type, SQLITE_FLOAT);
    EXPECT_EQ(rows[0][0].real, expected);
    // The partial form: b's best segment for a (a shorter piece of a as the query would differ;
    // here the whole of a, so that it is well defined when b is at least as long).
    if (prepared_[b].poses.length() >= prepared_[a].poses.length()) {
      engine::PartialOptions partial;
      const double expected_partial =
          engine::PartialMatch(measure, engine::SequenceFor(prepared_[a], measure),
                               engine::SequenceFor(prepared_[b], measure), partial, {})
              ->score;
      rows = Query("SELECT similarity(" + std::to_string(a) + ", " + std::to_string(b) + ", '" +
                   name + "', 'subsequence')");
      ASSERT_EQ(rows.size(), 1u) << error_;
      EXPECT_EQ(rows[0][0].real, expected_partial);
    }
  }
  // Default measure A-LTK; the score is the one used for ranking, so a clip is its own best.
  Rows self = Query("SELECT similarity(" + std::to_string(a) + ", " + std::to_string(a) +
                    ") > similarity(" + std::to_string(a) + ", " + std::to_string(b) + ")");
  ASSERT_EQ(self.size(), 1u) << error_;
  EXPECT_EQ(self[0][0].integer, 1);
}

TEST_F(SqlFunctionsTest, SimilarEqualsTheSessionQueryForEveryMeasureAndMode) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Session());
  const int64_t query = Id("demo_squat_big_002");
  for (engine::Measure measure :
       {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss}) {
    for (const char* mode : {"whole", "subsequence", "window"}) {
      const std::string name(engine::MeasureName(measure));
      SCOPED_TRACE(name + " " + mode);
      search::QueryOptions q;
      q.measure = measure;
      q.k = 4;
      q.partial = std::string(mode) != "whole";
      q.partial_options.mode = std::string(mode) == "window" ? engine::PartialMode::kSlidingWindow
                                                             : engine::PartialMode::kSubsequence;
      q.partial_options.slide = 7;
      MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult expected,
                                   session.QueryStored(query, -1, -1, q));
      const Rows rows = Query(
          "SELECT rank, motion_id, name, score, raw_score, start_frame, end_frame FROM similar(" +
          std::to_string(query) + ", '" + name + "', 4, '" + mode + "', 7)");
      ASSERT_EQ(rows.size(), expected.hits.size()) << error_;
      ASSERT_FALSE(rows.empty());
      for (size_t i = 0; i < rows.size(); ++i) {
        const search::SearchHit& hit = expected.hits[i];
        EXPECT_EQ(rows[i][0].integer, int64_t(i) + 1);
        EXPECT_EQ(rows[i][1].integer, hit.motion_id);
        EXPECT_EQ(rows[i][2].text, hit.name);
        EXPECT_EQ(rows[i][3].real, hit.score.score);
        EXPECT_EQ(rows[i][4].real, hit.score.raw_score);
        if (q.partial) {
          EXPECT_EQ(rows[i][5].integer, hit.score.start_frame);
          EXPECT_EQ(rows[i][6].integer, hit.score.end_frame);
          EXPECT_LE(rows[i][5].integer, rows[i][6].integer);
        } else {
          EXPECT_EQ(rows[i][5].type, SQLITE_NULL);
          EXPECT_EQ(rows[i][6].type, SQLITE_NULL);
        }
      }
    }
  }
}

TEST_F(SqlFunctionsTest, SimilarWithFilterJoinNamedArgumentsAndPaths) {
  const int64_t query = Id("demo_wave_normal_001");
  const std::string q = std::to_string(query);
  // The filter runs before ranking (the query's own filter), a WHERE on the join after it.
  Rows filtered = Query("SELECT s.motion_id, label(s.motion_id, 'style') FROM similar(" + q +
                        ", 'altk', 5, 'whole', 20, 'style = ''fast''') AS s");
  ASSERT_EQ(filtered.size(), 5u) << error_;  // the top 5 of the 12 fast motions
  for (const auto& row : filtered) EXPECT_EQ(row[1].text, "fast");
  // Named hidden columns give the same rows as positional arguments.
  const Rows positional = Query("SELECT motion_id, score FROM similar(" + q + ", 'dtw', 6)");
  const Rows named = Query("SELECT motion_id, score FROM similar WHERE query = " + q +
                           " AND measure = 'dtw' AND k = 6");
  ASSERT_EQ(positional.size(), 6u) << error_;
  ASSERT_EQ(named.size(), 6u) << error_;
  for (size_t i = 0; i < 6; ++i) {
    EXPECT_EQ(named[i][0].integer, positional[i][0].integer);
    EXPECT_EQ(named[i][1].real, positional[i][1].real);
  }
  // A join with motions and an ORDER BY the table already satisfies.
  const Rows joined = Query(
      "SELECT m.name, s.score FROM similar(" + q +
      ", 'altk', 8) AS s JOIN motions m ON m.id = s.motion_id WHERE m.frame_count > 0 ORDER BY "
      "s.score DESC");
  ASSERT_EQ(joined.size(), 8u) << error_;
  for (size_t i = 1; i < joined.size(); ++i) EXPECT_GE(joined[i - 1][1].real, joined[i][1].real);
  // Paths: JSON pairs of (query frame, motion frame), starting at (0, 0) for DTW.
  const Rows path =
      Query("SELECT path FROM similar(" + q + ", 'dtw', 1, 'whole', 20, '', 0, 1, 1)");
  ASSERT_EQ(path.size(), 1u) << error_;
  const nlohmann::json pairs = nlohmann::json::parse(path[0][0].text);
  ASSERT_TRUE(pairs.is_array());
  ASSERT_GT(pairs.size(), 10u);
  EXPECT_EQ(pairs[0], nlohmann::json::array({0, 0}));
}

TEST_F(SqlFunctionsTest, QueryByNameAndByFile) {
  const int64_t id = Id("demo_punch_big_003");
  const Rows by_id = Query("SELECT motion_id, score FROM similar(" + std::to_string(id) + ")");
  const Rows by_name = Query("SELECT motion_id, score FROM similar('demo_punch_big_003')");
  ASSERT_EQ(by_id.size(), 10u) << error_;
  ASSERT_EQ(by_name.size(), 10u) << error_;
  for (size_t i = 0; i < 10; ++i) EXPECT_EQ(by_id[i][0].integer, by_name[i][0].integer);
  // A file: the same motion written as BVH is a new clip, so it finds itself first (DTW: at
  // distance ~0, where A-LTK's per-cell cosines of near-identical takes can tie at 1).
  const cli::DemoMotion* punch = nullptr;
  for (const auto& d : *demo_) {
    if (d.motion.name == "demo_punch_big_003") punch = &d;
  }
  ASSERT_NE(punch, nullptr);
  const std::filesystem::path file = dir_ / "clip.bvh";
  std::ofstream(file) << WriteBvh(punch->motion, 0, punch->motion.frame_count - 1);
  const Rows by_file =
      Query("SELECT motion_id, score FROM similar('" + file.string() + "', 'dtw', 2)");
  ASSERT_EQ(by_file.size(), 2u) << error_;
  EXPECT_EQ(by_file[0][0].integer, id);
  const Rows missing = Query("SELECT * FROM similar('no_such_motion_or_file')");
  EXPECT_THAT(
      error_,
      HasSubstr("no stored motion with id or name 'no_such_motion_or_file' and no such file"));
  EXPECT_TRUE(missing.empty());
}

// Issue 16: fewer than k rows say why, as `mocapdb query` prints it under its table: the counts
// repeat on every row of similar(), and similar_stats() gives them in one row, also when
// similar() returns none.
TEST_F(SqlFunctionsTest, SimilarSaysWhyFewerThanKRowsCameBack) {
  const std::string q = std::to_string(Id("demo_wave_normal_001"));
  // A filter: 12 fast motions pass (the query is not one), all scored (no coarse filter: NULL).
  const Rows fast = Query(
      "SELECT rank, passed_filter, scored, skipped_short, other_layouts, coarse_filter FROM "
      "similar(" +
      q + ", 'altk', 20, 'whole', 20, 'style = ''fast''')");
  ASSERT_EQ(fast.size(), 12u) << error_;
  for (size_t i = 0; i < fast.size(); ++i) {
    EXPECT_EQ(fast[i][0].integer, int64_t(i) + 1);
    EXPECT_EQ(fast[i][1].integer, 12);
    EXPECT_EQ(fast[i][2].integer, 12);
    EXPECT_EQ(fast[i][3].integer, 0);
    EXPECT_EQ(fast[i][4].integer, 0);
    EXPECT_EQ(fast[i][5].type, SQLITE_NULL);
  }
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchSession session, Session());
  search::QueryOptions options;
  options.k = 20;
  options.where = "style = 'fast'";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(search::SearchResult expected,
                               session.QueryStored(Id("demo_wave_normal_001"), -1, -1, options));
  const std::string stats_columns =
      "SELECT hits, passed_filter, scored, skipped_short, other_layouts, coarse_filter, "
      "comparison FROM similar_stats";
  Rows stats = Query(stats_columns + "(" + q + ", 'altk', 20, 'whole', 20, 'style = ''fast''')");
  ASSERT_EQ(stats.size(), 1u) << error_;
  EXPECT_EQ(stats[0][0].integer, 12);
  EXPECT_EQ(stats[0][1].integer, 12);
  EXPECT_EQ(stats[0][2].integer, 12);
  EXPECT_EQ(stats[0][3].integer, 0);
  EXPECT_EQ(stats[0][4].integer, 0);
  EXPECT_EQ(stats[0][5].type, SQLITE_NULL);
  EXPECT_EQ(stats[0][6].text, expected.comparison);
  EXPECT_FALSE(stats[0][6].text.empty());

  // No motion passes: similar() has no row to carry the counts, similar_stats() does.
  const std::string none = ", 'altk', 10, 'whole', 20, 'style = ''none''')";
  EXPECT_TRUE(Query("SELECT * FROM similar(" + q + none).empty());
  EXPECT_EQ(error_, "");
  stats = Query(stats_columns + "(" + q + none);
  ASSERT_EQ(stats.size(), 1u) << error_;
  EXPECT_EQ(stats[0][0].integer, 0);
  EXPECT_EQ(stats[0][1].integer, 0);
  EXPECT_EQ(stats[0][2].integer, 0);
  EXPECT_EQ(stats[0][3].integer, 0);
  EXPECT_EQ(stats[0][4].integer, 0);
  EXPECT_EQ(stats[0][5].type, SQLITE_NULL);

  // Partial with the longest motion as the query: every shorter motion is skipped.
  int64_t longest = 0;
  int longest_frames = 0;
  for (const auto& [id, prepared] : prepared_) {
    if (prepared.poses.source_frames > longest_frames) {
      longest = id;
      longest_frames = prepared.poses.source_frames;
    }
  }
  int shorter = 0;
  for (const auto& [id, prepared] : prepared_) {
    shorter += prepared.poses.source_frames < longest_frames ? 1 : 0;
  }
  ASSERT_GT(shorter, 0);
  const int others = static_cast<int>(prepared_.size()) - 1;
  const std::string l = std::to_string(longest);
  stats = Query(stats_columns + "(" + l + ", 'dtw', 100, 'subsequence')");
  ASSERT_EQ(stats.size(), 1u) << error_;
  EXPECT_EQ(stats[0][0].integer, others - shorter);
  EXPECT_EQ(stats[0][1].integer, others);
  EXPECT_EQ(stats[0][2].integer, others - shorter);
  EXPECT_EQ(stats[0][3].integer, shorter);
  EXPECT_EQ(stats[0][4].integer, 0);
  const Rows partial =
      Query("SELECT count(*), min(skipped_short), max(skipped_short) FROM similar(" + l +
            ", 'dtw', 100, 'subsequence')");
  ASSERT_EQ(partial.size(), 1u) << error_;
  EXPECT_EQ(partial[0][0].integer, others - shorter);
  if (others > shorter) {
    EXPECT_EQ(partial[0][1].integer, shorter);
    EXPECT_EQ(partial[0][2].integer, shorter);
  }
  // similarity() of such a pair is an error saying why, not a silent NULL.
  const int64_t short_one = std::find_if(prepared_.begin(), prepared_.end(), [&](const auto& p) {
                              return p.second.poses.source_frames < longest_frames;
                            })->first;
  EXPECT_TRUE(
      Query("SELECT similarity(" + l + ", " + std::to_string(short_one) + ", 'dtw', 'subsequence')")
          .empty());
  EXPECT_THAT(error_,
              HasSubstr("similarity: motions " + l + " and " + std::to_string(short_one) + ": "));
  EXPECT_THAT(error_, HasSubstr(": partial matching needs a motion at least as long"));
}

// Issue 16: motions of another joint layout (another rig) are counted in other_layouts, on every
// row and in similar_stats(); similarity() across layouts is an error naming both.
TEST_F(SqlFunctionsTest, SimilarCountsOtherLayouts) {
  std::vector<int64_t> small_ids;
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    for (int k = 0; k < 2; ++k) {
      const Motion small = mocapdb::testing::SmallRigMotion(k);
      MOCAPDB_ASSERT_OK_AND_ASSIGN(
          search::PreparedForStorage p,
          search::PrepareForStorage(small, config_.config, config_.stored.id));
      MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(small, small.name, p.row));
      small_ids.push_back(put.id);
    }
  }
  const int demo = static_cast<int>(demo_->size());
  const std::string q = std::to_string(Id("demo_walk_big_001"));
  const Rows rows =
      Query("SELECT passed_filter, scored, other_layouts FROM similar(" + q + ", 'altk', 100)");
  ASSERT_EQ(rows.size(), size_t(demo - 1)) << error_;
  for (const auto& row : rows) {
    EXPECT_EQ(row[0].integer, demo - 1);
    EXPECT_EQ(row[1].integer, demo - 1);
    EXPECT_EQ(row[2].integer, 2);
  }
  const std::string s = std::to_string(small_ids[0]);
  const Rows small = Query("SELECT motion_id, other_layouts FROM similar(" + s + ", 'dtw', 10)");
  ASSERT_EQ(small.size(), 1u) << error_;  // the other small motion only
  EXPECT_EQ(small[0][0].integer, small_ids[1]);
  EXPECT_EQ(small[0][1].integer, demo);
  const Rows stats =
      Query("SELECT hits, passed_filter, other_layouts FROM similar_stats WHERE query = " + s +
            " AND measure = 'dtw' AND k = 10");
  ASSERT_EQ(stats.size(), 1u) << error_;
  EXPECT_EQ(stats[0][0].integer, 1);
  EXPECT_EQ(stats[0][1].integer, 1);
  EXPECT_EQ(stats[0][2].integer, demo);
  EXPECT_TRUE(Query("SELECT similarity(" + s + ", " + q + ", 'dtw')").empty());
  EXPECT_EQ(error_, "similarity: motions " + s + " and " + q +
                        ": different joint layouts (12 and 66 values per pose): motions of "
                        "different rigs are not comparable");
}

TEST_F(SqlFunctionsTest, LabelAndLabels) {
  const std::string id = std::to_string(Id("demo_walk_big_002"));
  Rows rows = Query("SELECT label(" + id + ", 'content'), label(" + id + ", 'nothing'), labels(" +
                    id + "), labels(99999)");
  ASSERT_EQ(rows.size(), 1u) << error_;
  EXPECT_EQ(rows[0][0].text, "walk");
  EXPECT_EQ(rows[0][1].type, SQLITE_NULL);
  EXPECT_EQ(rows[0][2].text, R"({"content":"walk","style":"big"})");
  EXPECT_EQ(rows[0][3].type, SQLITE_NULL);
  rows = Query("SELECT count(*) FROM motions WHERE label(id, 'style') = 'noisy'");
  ASSERT_EQ(rows.size(), 1u) << error_;
  EXPECT_EQ(rows[0][0].integer, 12);  // 4 contents x 3 takes
}

TEST_F(SqlFunctionsTest, BadArgumentsAreSqlErrors) {
  const std::string a = std::to_string(Id("demo_walk_normal_001"));
  struct Case {
    std::string sql, message;
  };
  const std::vector<Case> cases = {
      {"SELECT similarity(NULL, 1)",
       "similarity(): argument 1 (a motion id): must be an integer, got NULL"},
      {"SELECT similarity(1, 'abc')",
       "similarity(): argument 2 (a motion id): must be an integer, got text 'abc'"},
      {"SELECT similarity(1, 2.5)", "argument 2 (a motion id): must be an integer, got real 2.5"},
      {"SELECT similarity(1, x'00ff')", "got a blob of 2 bytes"},
      {"SELECT similarity(" + a + ", " + a + ", 'cosine')",
       "unknown measure 'cosine'; choose altk, dtw or amss"},
      {"SELECT similarity(" + a + ", " + a + ", 'altk', 'half')",
       "unknown mode 'half'; choose whole, subsequence or window"},
      {"SELECT similarity(" + a + ", 99999)", "motion 99999"},
      {"SELECT label(NULL, 'content')",
       "label(): argument 1 (a motion id): must be an integer, got NULL"},
      {"SELECT label(1, 5)", "label(): argument 2 (a label key): must be text, got 5"},
      {"SELECT * FROM similar", "similar: the query argument is required"},
      {"SELECT * FROM similar(1) WHERE k > 3", "the argument column 'k' takes '=' only"},
      {"SELECT * FROM similar(1, 'altk', 0)",
       "similar(): argument 3 (k): must be between 1 and 1000000, got 0"},
      {"SELECT * FROM similar(NULL)",
       "similar(): argument 1 (the query): must be a motion id, a motion name or a file path, got "
       "NULL"},
      {"SELECT * FROM similar(1, 'altk', 5, 'whole', 20, 'no_such_column = 1')", "no_such_column"},
      {"SELECT * FROM similar(99999)", "motion 99999"},
      {"SELECT * FROM similar_stats",
       "similar_stats: the query argument is required: similar_stats(query [, measure"},
      {"SELECT * FROM similar_stats(1) WHERE k > 3",
       "similar_stats: the argument column 'k' takes '=' only"},
      {"SELECT * FROM similar_stats(1, 'altk', 0)",
       "similar(): argument 3 (k): must be between 1 and 1000000, got 0"},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.sql);
    const Rows rows = Query(c.sql);
    EXPECT_TRUE(rows.empty());
    EXPECT_THAT(error_, HasSubstr(c.message));
  }
  // A join that supplies the query from another table is a valid plan (SQLite orders it).
  const Rows joined = Query(
      "SELECT count(*) FROM motions m, similar AS s WHERE s.query = m.id AND s.k = 2 AND m.id <= "
      "3");
  ASSERT_EQ(joined.size(), 1u) << error_;
  EXPECT_EQ(joined[0][0].integer, 6);
}

TEST_F(SqlFunctionsTest, NotAFileIsAnError) {
  sqlite3* memory = nullptr;
  ASSERT_EQ(sqlite3_open(":memory:", &memory), SQLITE_OK);
  ASSERT_THAT(sql::RegisterSqlFunctions(memory), testing::IsOk());
  sqlite3_stmt* stmt = nullptr;
  ASSERT_EQ(sqlite3_prepare_v2(memory, "SELECT similarity(1, 2)", -1, &stmt, nullptr), SQLITE_OK);
  EXPECT_EQ(sqlite3_step(stmt), SQLITE_ERROR);
  EXPECT_THAT(sqlite3_errmsg(memory), HasSubstr("the main database is not a file"));
  sqlite3_finalize(stmt);
  sqlite3_close(memory);
}

TEST_F(SqlFunctionsTest, SeesMotionsAddedByAnotherConnection) {
  const std::string q = std::to_string(Id("demo_walk_normal_001"));
  const Rows before = Query("SELECT count(*) FROM similar(" + q + ", 'altk', 1000)");
  ASSERT_EQ(before.size(), 1u) << error_;
  EXPECT_EQ(before[0][0].integer, int64_t(demo_->size()) - 1);
  {
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(path_, {}));
    Motion copy = demo_->front().motion;
    copy.name = "added_later";
    copy.source = "added_later.bvh";  // a new source: not an update of the first motion
    copy.positions *= 1.01f;          // different content, so not a duplicate
    for (double& v : copy.channels) v *= 1.01;
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        search::PreparedForStorage p,
        search::PrepareForStorage(copy, config_.config, config_.stored.id));
    ASSERT_THAT(archive.Put(copy, copy.name, p.row).status(), testing::IsOk());
  }
  const Rows after = Query("SELECT count(*) FROM similar(" + q + ", 'altk', 1000)");
  ASSERT_EQ(after.size(), 1u) << error_;
  EXPECT_EQ(after[0][0].integer, int64_t(demo_->size()));
}

}  // namespace
}  // namespace mocapdb
