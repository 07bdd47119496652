// File: model/status.h
//
// Status and Result<T>: expected failures as values (house rule 7). A Status is one null pointer
// when OK; an error carries a code and a two-part message, the place ("walk.bvh:212") and the
// fault ("expected 6 channels, found 3"), printed as "place: fault". Result<T> holds either a T
// or an error Status. Both live in the bottom target (mocapdb_motion) so that every layer can use
// them. Thread-compatible: distinct objects may be used from distinct threads.
//
// Usage:
//   Result<Motion> m = ReadBvhFile(path);
//   if (!m.ok()) return m.status().WithContext("import");
//   MOCAPDB_ASSIGN_OR_RETURN(Motion motion, ReadBvhFile(path));
//   MOCAPDB_RETURN_IF_ERROR(archive.Put(motion));
#ifndef MOCAPDB_MODEL_STATUS_H_
#define MOCAPDB_MODEL_STATUS_H_

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace mocapdb {

// The kinds of failure. Return the most specific one. Values are stable (they map to exit codes).
enum class StatusCode : int {
  kOk = 0,
  kInvalidArgument = 1,  // the caller's input is malformed: a bad file, flag or value
  kNotFound = 2,         // a named file, motion, joint or label does not exist
  kCorruption = 3,       // stored data fails its own checks
  kIOError = 4,          // the operating system or SQLite could not read or write
  kBusy = 5,             // the archive is locked by another writer beyond the busy timeout
  kNotSupported = 6,     // valid input that this version cannot handle
  kInternal = 7,         // a bug: an invariant of mocapdb itself failed
  kCancelled = 8,        // the caller asked to stop (a cancelled or timed-out query)
};

// Returns the code's name, e.g. "InvalidArgument".
std::string_view StatusCodeName(StatusCode code);

class [[nodiscard]] Status {
 public:
  // An OK status.
  Status() noexcept = default;
  Status(StatusCode code, std::string_view place, std::string_view fault);

  Status(const Status& other);
  Status& operator=(const Status& other);
  Status(Status&&) noexcept = default;
  Status& operator=(Status&&) noexcept = default;
  ~Status() = default;

  static Status Ok() { return Status(); }
  static Status InvalidArgument(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kInvalidArgument, place, fault);
  }
  static Status NotFound(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kNotFound, place, fault);
  }
  static Status Corruption(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kCorruption, place, fault);
  }
  static Status IOError(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kIOError, place, fault);
  }
  static Status Busy(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kBusy, place, fault);
  }
  static Status NotSupported(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kNotSupported, place, fault);
  }
  static Status Internal(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kInternal, place, fault);
  }
  static Status Cancelled(std::string_view place, std::string_view fault = {}) {
    return Status(StatusCode::kCancelled, place, fault);
  }

  bool ok() const { return state_ == nullptr; }
  StatusCode code() const { return state_ ? state_->code : StatusCode::kOk; }
  bool IsInvalidArgument() const { return code() == StatusCode::kInvalidArgument; }
  bool IsNotFound() const { return code() == StatusCode::kNotFound; }
  bool IsCorruption() const { return code() == StatusCode::kCorruption; }
  bool IsIOError() const { return code() == StatusCode::kIOError; }
  bool IsBusy() const { return code() == StatusCode::kBusy; }
  bool IsNotSupported() const { return code() == StatusCode::kNotSupported; }
  bool IsCancelled() const { return code() == StatusCode::kCancelled; }

  // "place: fault" (or just one of them when the other is empty); "" when OK.
  std::string_view message() const { return state_ ? std::string_view(state_->message) : ""; }
  // "InvalidArgument: place: fault", or "OK".
  std::string ToString() const;

  // Returns a copy whose message is prefixed by "context: ". OK stays OK.
  Status WithContext(std::string_view context) const;

 private:
  struct State {
    StatusCode code;
    std::string message;
  };
  std::unique_ptr<State> state_;
};

// Either a value or an error. Accessing value() of an error is a programmer error (asserted).
template <typename T>
class [[nodiscard]] Result {
 public:
  Result(T value) : value_(std::move(value)) {}         // NOLINT: implicit by design
  Result(Status status) : status_(std::move(status)) {  // NOLINT: implicit by design
    if (status_.ok()) status_ = Status::Internal("Result", "constructed from an OK status");
  }

  bool ok() const { return value_.has_value(); }
  const Status& status() const& { return status_; }
  Status status() && { return std::move(status_); }

  const T& value() const& { return Check(), *value_; }
  T& value() & { return Check(), *value_; }
  T&& value() && { return Check(), std::move(*value_); }
  const T& operator*() const& { return value(); }
  T& operator*() & { return value(); }
  T&& operator*() && { return std::move(*this).value(); }
  const T* operator->() const { return &value(); }
  T* operator->() { return &value(); }

 private:
  void Check() const;
  Status status_;
  std::optional<T> value_;
};

namespace internal {
[[noreturn]] void DieOnBadResultAccess(const Status& status);
[[noreturn]] void DieOnFailedCheck(const char* file, int line, const char* condition,
                                   std::string_view message);
inline Status AsStatus(const Status& status) { return status; }
template <typename T>
Status AsStatus(const Result<T>& result) {
  return result.status();
}
}  // namespace internal

template <typename T>
void Result<T>::Check() const {
  if (!value_.has_value()) internal::DieOnBadResultAccess(status_);
}

}  // namespace mocapdb

#define MOCAPDB_CONCAT_INNER_(a, b) a##b
#define MOCAPDB_CONCAT_(a, b) MOCAPDB_CONCAT_INNER_(a, b)

// Returns from the current function when `expr` (a Status or Result) is an error.
#define MOCAPDB_RETURN_IF_ERROR(expr)                                          \
  do {                                                                         \
    ::mocapdb::Status mocapdb_status_ = ::mocapdb::internal::AsStatus((expr)); \
    if (!mocapdb_status_.ok()) return mocapdb_status_;                         \
  } while (false)

// Evaluates `rexpr` (a Result<T>); on error returns its status, else moves the value into `lhs`,
// which may be a declaration ("Motion m") or an existing variable.
#define MOCAPDB_ASSIGN_OR_RETURN(lhs, rexpr) \
  MOCAPDB_ASSIGN_OR_RETURN_IMPL_(MOCAPDB_CONCAT_(mocapdb_result_, __LINE__), lhs, rexpr)
#define MOCAPDB_ASSIGN_OR_RETURN_IMPL_(result, lhs, rexpr) \
  auto result = (rexpr);                                   \
  if (!result.ok()) return std::move(result).status();     \
  lhs = std::move(result).value()

// Guards programmer errors only (house rule 10); user input always ends in a Status.
// Active in every build type: the checks are cheap and a silent wrong answer is worse.
#define MOCAPDB_DCHECK(condition, message)                                              \
  do {                                                                                  \
    if (!(condition))                                                                   \
      ::mocapdb::internal::DieOnFailedCheck(__FILE__, __LINE__, #condition, (message)); \
  } while (false)

#endif  // MOCAPDB_MODEL_STATUS_H_
