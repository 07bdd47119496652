// Tests for model/status.h.
#include "model/status.h"

#include <gtest/gtest.h>

#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using testing::IsOk;
using testing::StatusIs;

TEST(StatusTest, DefaultIsOk) {
  Status s;
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(s.ToString(), "OK");
  EXPECT_EQ(s.message(), "");
}

TEST(StatusTest, MessageJoinsPlaceAndFault) {
  Status s = Status::Corruption("walk.bvh:212", "expected 6 channels, found 3");
  EXPECT_EQ(s.code(), StatusCode::kCorruption);
  EXPECT_EQ(s.message(), "walk.bvh:212: expected 6 channels, found 3");
  EXPECT_EQ(s.ToString(), "Corruption: walk.bvh:212: expected 6 channels, found 3");
  EXPECT_EQ(Status::NotFound("joint Foo").message(), "joint Foo");
}

TEST(StatusTest, WithContextPrefixes) {
  Status s = Status::IOError("a.db", "disk full").WithContext("import");
  EXPECT_THAT(s, StatusIs(StatusCode::kIOError, "import: a.db: disk full"));
  EXPECT_THAT(Status().WithContext("x"), IsOk());
}

TEST(StatusTest, CopyIsDeep) {
  Status a = Status::Busy("archive");
  Status b = a;
  a = Status();
  EXPECT_TRUE(a.ok());
  EXPECT_EQ(b.message(), "archive");
}

Result<int> Half(int x) {
  if (x % 2 != 0) return Status::InvalidArgument("Half", "odd value " + std::to_string(x));
  return x / 2;
}

Result<int> Quarter(int x) {
  MOCAPDB_ASSIGN_OR_RETURN(int h, Half(x));
  MOCAPDB_ASSIGN_OR_RETURN(h, Half(h));
  return h;
}

TEST(ResultTest, PropagatesErrorsAndValues) {
  EXPECT_EQ(*Quarter(8), 2);
  EXPECT_THAT(Quarter(6), StatusIs(StatusCode::kInvalidArgument, "odd value 3"));
}

TEST(ResultTest, OkStatusBecomesInternalError) {
  Result<int> r = Status();
  EXPECT_THAT(r, StatusIs(StatusCode::kInternal, "OK status"));
}

}  // namespace
}  // namespace mocapdb
