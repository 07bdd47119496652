// Tests for suggested labels (storage/archive.h: PutSuggestedLabels, AcceptSuggestedLabel,
// RejectSuggestedLabel, MotionInfo::suggested; schema v5), on both backends: a suggestion never
// replaces a given label, a later given label replaces a suggestion, a failed write changes
// nothing, and --where tells suggested from given labels (the label columns and `labels` are
// given labels only; `suggested_labels` holds the suggestions).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "storage/archive.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::testing::ElementsAre;
using ::testing::IsEmpty;
using testing::IsOk;
using ::testing::MatchesRegex;
using testing::StatusIs;

LabelSuggestion Suggest(int64_t id, std::string key, std::string value, double confidence) {
  LabelSuggestion row;
  row.motion_id = id;
  row.key = std::move(key);
  row.label.value = std::move(value);
  row.label.confidence = confidence;
  row.label.method = "knn altk k=3 configuration 1";
  return row;
}

class SuggestedLabelsTest : public testing::BothBackendsTest {
 protected:
  void SetUp() override {
    BothBackendsTest::SetUp();
    if (IsSkipped() || HasFatalFailure()) return;
    archive_ = std::make_unique<Archive>(OpenNew());
    Motion walk = testing::MakeMotion("walk", 4);
    walk.labels = {{"content", "walk"}, {"style", "happy"}};
    Motion run = testing::MakeMotion("run", 4, 2.0f);
    run.labels = {{"content", "run"}};
    Motion unknown = testing::MakeMotion("unknown", 4, 3.0f);
    ASSERT_THAT(archive_->Put(walk, "h1"), IsOk());     // 1
    ASSERT_THAT(archive_->Put(run, "h2"), IsOk());      // 2
    ASSERT_THAT(archive_->Put(unknown, "h3"), IsOk());  // 3
  }

  std::vector<int64_t> Ids(std::string_view where) {
    Result<std::vector<int64_t>> ids = archive_->ListIds(where);
    EXPECT_THAT(ids, IsOk()) << where;
    return ids.ok() ? *ids : std::vector<int64_t>{};
  }

  std::unique_ptr<Archive> archive_;
};
INSTANTIATE_TEST_SUITE_P(Backends, SuggestedLabelsTest, testing::BothBackends(),
                         testing::BackendName);

TEST_P(SuggestedLabelsTest, StoredApartAndNeverOverAGivenLabel) {
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      const int64_t stored,
      archive_->PutSuggestedLabels({Suggest(3, "content", "walk", 0.75),
                                    Suggest(2, "style", "proud", 0.5),
                                    Suggest(1, "style", "sad", 1.0),  // 1 has style given
                                    Suggest(2, "content", "walk", 0.9)}));
  EXPECT_EQ(stored, 2);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo unknown, archive_->Info(3));
  EXPECT_THAT(unknown.labels, IsEmpty());
  ASSERT_EQ(unknown.suggested.size(), 1u);
  const SuggestedLabel& s = unknown.suggested.at("content");
  EXPECT_EQ(s.value, "walk");
  EXPECT_EQ(s.confidence, 0.75);
  EXPECT_EQ(s.method, "knn altk k=3 configuration 1");
  EXPECT_THAT(s.suggested_at, MatchesRegex("[0-9]{4}-[0-9]{2}-[0-9]{2}T[0-9:]{8}Z"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo walk, archive_->Info(1));
  EXPECT_EQ(walk.labels, (Labels{{"content", "walk"}, {"style", "happy"}}));
  EXPECT_THAT(walk.suggested, IsEmpty());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo run, archive_->Info(2));
  EXPECT_EQ(run.labels, (Labels{{"content", "run"}}));
  ASSERT_EQ(run.suggested.size(), 1u);
  EXPECT_EQ(run.suggested.at("style").value, "proud");
  // List carries them too; Load's Motion has the given labels only.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<MotionInfo> all, archive_->List());
  ASSERT_EQ(all.size(), 3u);
  EXPECT_EQ(all[2].suggested.at("content").confidence, 0.75);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive_->Load(3));
  EXPECT_THAT(loaded.labels, IsEmpty());
  // The browser's filter offers given values only.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(auto values, archive_->LabelValues());
  EXPECT_THAT(values.at("style"), ElementsAre("happy"));
}

TEST_P(SuggestedLabelsTest, ALaterSuggestionReplacesAnEarlierOne) {
  ASSERT_THAT(archive_->PutSuggestedLabels({Suggest(3, "content", "walk", 0.75)}), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const int64_t stored,
                               archive_->PutSuggestedLabels({Suggest(3, "content", "run", 0.25)}));
  EXPECT_EQ(stored, 1);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, archive_->Info(3));
  EXPECT_EQ(info.suggested.at("content").value, "run");
  EXPECT_EQ(info.suggested.at("content").confidence, 0.25);
  EXPECT_EQ(Count(*archive_, "suggested_labels"), 1);
}

TEST_P(SuggestedLabelsTest, AGivenLabelReplacesASuggestion) {
  ASSERT_THAT(archive_->PutSuggestedLabels(
                  {Suggest(3, "content", "walk", 0.75), Suggest(3, "style", "sad", 0.5)}),
              IsOk());
  ASSERT_THAT(archive_->SetLabel(3, "content", "jump"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, archive_->Info(3));
  EXPECT_EQ(info.labels, (Labels{{"content", "jump"}}));
  ASSERT_EQ(info.suggested.size(), 1u);
  EXPECT_EQ(info.suggested.at("style").value, "sad");
}

TEST_P(SuggestedLabelsTest, AcceptMakesItGivenAndRejectRemovesIt) {
  ASSERT_THAT(archive_->PutSuggestedLabels(
                  {Suggest(3, "content", "walk", 0.75), Suggest(3, "style", "sad", 0.5)}),
              IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(const std::string value,
                               archive_->AcceptSuggestedLabel(3, "content"));
  EXPECT_EQ(value, "walk");
  ASSERT_THAT(archive_->RejectSuggestedLabel(3, "style"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, archive_->Info(3));
  EXPECT_EQ(info.labels, (Labels{{"content", "walk"}}));
  EXPECT_THAT(info.suggested, IsEmpty());
  EXPECT_THAT(archive_->AcceptSuggestedLabel(3, "style").status(),
              StatusIs(StatusCode::kNotFound, "motion 3 has no suggested label \"style\""));
  EXPECT_THAT(archive_->RejectSuggestedLabel(3, "content"),
              StatusIs(StatusCode::kNotFound, "motion 3 has no suggested label \"content\""));
  EXPECT_THAT(archive_->RejectSuggestedLabel(99, "content"),
              StatusIs(StatusCode::kNotFound, "motion 99 has no suggested label \"content\""));
}

TEST_P(SuggestedLabelsTest, BadRowsWriteNothing) {
  ASSERT_THAT(archive_->PutSuggestedLabels({Suggest(3, "content", "walk", 0.75)}), IsOk());
  const std::string before = Dump(*archive_);
  EXPECT_THAT(
      archive_->PutSuggestedLabels(
          {Suggest(2, "style", "sad", 0.5), Suggest(3, "content", "run", 1.5)}),
      StatusIs(StatusCode::kInvalidArgument,
               "motion 3: suggested label: confidence 1.5 of \"content\" is not in [0, 1]"));
  EXPECT_THAT(archive_->PutSuggestedLabels({Suggest(3, "", "x", 0.5)}),
              StatusIs(StatusCode::kInvalidArgument, "motion 3: suggested label: empty key"));
  EXPECT_THAT(archive_->PutSuggestedLabels({Suggest(3, "style", "", 0.5)}),
              StatusIs(StatusCode::kInvalidArgument,
                       "motion 3: suggested label: empty value for key \"style\""));
  EXPECT_THAT(archive_->PutSuggestedLabels({Suggest(3, "style", "x", std::nan(""))}),
              StatusIs(StatusCode::kInvalidArgument, "is not in [0, 1]"));
  // An unknown motion after a good row: the good row is rolled back too.
  EXPECT_THAT(archive_->PutSuggestedLabels(
                  {Suggest(2, "style", "sad", 0.5), Suggest(42, "style", "sad", 0.5)}),
              StatusIs(StatusCode::kNotFound, "no motion 42"));
  EXPECT_EQ(Dump(*archive_), before);
}

TEST_P(SuggestedLabelsTest, AnUpdateInPlaceOrARemovalDropsSuggestions) {
  ASSERT_THAT(archive_->PutSuggestedLabels(
                  {Suggest(3, "content", "walk", 0.75), Suggest(2, "style", "sad", 0.5)}),
              IsOk());
  // Same source, new content: the suggestion was made from the old frames.
  ASSERT_THAT(archive_->Put(testing::MakeMotion("unknown", 5, 3.0f), "h3-new"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, archive_->Info(3));
  EXPECT_THAT(info.suggested, IsEmpty());
  ASSERT_THAT(archive_->Remove({2}), IsOk());
  EXPECT_EQ(Count(*archive_, "suggested_labels"), 0);
}

TEST_P(SuggestedLabelsTest, WhereTellsSuggestedFromGiven) {
  ASSERT_THAT(archive_->PutSuggestedLabels(
                  {Suggest(3, "content", "walk", 0.75), Suggest(2, "style", "happy", 0.5)}),
              IsOk());
  // A label column and `labels` hold given labels only: today's filters keep their meaning.
  EXPECT_THAT(Ids("content = 'walk'"), ElementsAre(1));
  EXPECT_THAT(Ids("style = 'happy'"), ElementsAre(1));
  EXPECT_THAT(Ids("id IN (SELECT motion_id FROM labels WHERE key = 'content')"), ElementsAre(1, 2));
  EXPECT_THAT(Ids("content IS NULL"), ElementsAre(3));
  // Suggestions are their own relation, with their confidence.
  EXPECT_THAT(Ids("id IN (SELECT motion_id FROM suggested_labels WHERE key = 'content' AND "
                  "value = 'walk')"),
              ElementsAre(3));
  EXPECT_THAT(Ids("id IN (SELECT motion_id FROM suggested_labels WHERE confidence >= 0.6)"),
              ElementsAre(3));
  EXPECT_THAT(Ids("style = 'happy' OR id IN (SELECT motion_id FROM suggested_labels WHERE key = "
                  "'style' AND value = 'happy')"),
              ElementsAre(1, 2));
  // A key that only has suggestions gets no label column (the columns are the given keys).
  ASSERT_THAT(archive_->PutSuggestedLabels({Suggest(3, "tempo", "fast", 0.5)}), IsOk());
  EXPECT_THAT(archive_->ListIds("tempo IS NULL").status(),
              StatusIs(StatusCode::kInvalidArgument, "tempo"));  // each backend's own wording
}

TEST_P(SuggestedLabelsTest, ReadOnlyHandlesRefuseSuggestionWrites) {
  ASSERT_THAT(archive_->PutSuggestedLabels({Suggest(3, "content", "walk", 0.75)}), IsOk());
  OpenOptions options;
  options.read_only = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive reader, Archive::Open(store_.location(), options));
  EXPECT_THAT(reader.PutSuggestedLabels({Suggest(3, "style", "x", 0.5)}).status(),
              StatusIs(StatusCode::kNotSupported, "read-only"));
  EXPECT_THAT(reader.AcceptSuggestedLabel(3, "content").status(),
              StatusIs(StatusCode::kNotSupported, "read-only"));
  EXPECT_THAT(reader.RejectSuggestedLabel(3, "content"),
              StatusIs(StatusCode::kNotSupported, "read-only"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(MotionInfo info, reader.Info(3));
  EXPECT_EQ(info.suggested.at("content").value, "walk");
}

}  // namespace
}  // namespace mocapdb
