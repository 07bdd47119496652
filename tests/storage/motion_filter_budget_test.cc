// Regression tests for the --where work budget (storage/motion_filter.cc, issue 7): a filter
// whose expression never ends is interrupted with a clear error instead of hanging, the archive
// stays usable, and ordinary filters (and other statements on the connection) are unaffected.
#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "storage/archive.h"
#include "storage/content_hash.h"
#include "tests/storage/archive_test_util.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::MakeMotion;
using ::mocapdb::testing::ScratchDir;
using ::mocapdb::testing::StatusIs;

TEST(MotionFilterBudgetTest, RunawayRecursiveFilterIsInterrupted) {
  ScratchDir dir;
  OpenOptions options;
  options.create_if_missing = true;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Archive archive, Archive::Open(dir / "a.mocapdb", options));
  for (int i = 0; i < 3; ++i) {
    Motion motion = MakeMotion("take" + std::to_string(i), 3, 1.0f + i);
    motion.labels = {{"content", i == 1 ? "run" : "walk"}};
    MOCAPDB_ASSERT_OK_AND_ASSIGN(PutResult put, archive.Put(motion, ContentHash(motion.name)));
  }
  // Before the budget this never returned.
  EXPECT_THAT(archive
                  .ListIds("(WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c) "
                           "SELECT count(*) FROM c) > 0")
                  .status(),
              StatusIs(StatusCode::kInvalidArgument, "--where: interrupted"));
  // The connection goes on: filters, writes and loads work, and a bounded recursion is fine.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<int64_t> walks, archive.ListIds("content = 'walk'"));
  EXPECT_EQ(walks, (std::vector<int64_t>{1, 3}));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      std::vector<int64_t> bounded,
      archive.ListIds("(WITH RECURSIVE c(x) AS (SELECT 1 UNION ALL SELECT x + 1 FROM c "
                      "WHERE x < 100000) SELECT count(*) FROM c) = 100000"));
  EXPECT_EQ(bounded.size(), 3u);
  EXPECT_THAT(archive.SetLabel(2, "style", "sad"), IsOk());
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion loaded, archive.Load(2));
  EXPECT_EQ(loaded.labels.at("style"), "sad");
}

}  // namespace
}  // namespace mocapdb
