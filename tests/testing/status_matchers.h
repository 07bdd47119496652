// Test matchers for Status and Result<T> (house rule 14): IsOk() and StatusIs(code, substring).
// There is on purpose no "is not OK": a test names the failure it expects.
#ifndef MOCAPDB_TESTS_TESTING_STATUS_MATCHERS_H_
#define MOCAPDB_TESTS_TESTING_STATUS_MATCHERS_H_

#include <gmock/gmock.h>

#include <string>

#include "model/status.h"

namespace mocapdb::testing {

inline const Status& GetStatus(const Status& s) { return s; }
template <typename T>
const Status& GetStatus(const Result<T>& r) {
  return r.status();
}

MATCHER(IsOk, "is OK") {
  const Status& s = GetStatus(arg);
  if (!s.ok()) *result_listener << "whose status is " << s.ToString();
  return s.ok();
}

// Matches an error with this code whose message contains `substring`.
MATCHER_P2(StatusIs, code, substring,
           std::string("is ") + std::string(StatusCodeName(code)) + " containing \"" +
               std::string(substring) + "\"") {
  const Status& s = GetStatus(arg);
  *result_listener << "whose status is " << s.ToString();
  return s.code() == code && std::string(s.message()).find(substring) != std::string::npos;
}

}  // namespace mocapdb::testing

#define MOCAPDB_ASSERT_OK_AND_ASSIGN(lhs, rexpr) \
  MOCAPDB_ASSERT_OK_AND_ASSIGN_IMPL_(MOCAPDB_CONCAT_(assert_result_, __LINE__), lhs, rexpr)
#define MOCAPDB_ASSERT_OK_AND_ASSIGN_IMPL_(result, lhs, rexpr) \
  auto result = (rexpr);                                       \
  ASSERT_TRUE(result.ok()) << result.status().ToString();      \
  lhs = std::move(result).value()

#endif  // MOCAPDB_TESTS_TESTING_STATUS_MATCHERS_H_
