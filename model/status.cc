// Status and Result<T>: see status.h.
#include "model/status.h"

#include <cstdio>
#include <cstdlib>

namespace mocapdb {

std::string_view StatusCodeName(StatusCode code) {
  switch (code) {
    case StatusCode::kOk:
      return "OK";
    case StatusCode::kInvalidArgument:
      return "InvalidArgument";
    case StatusCode::kNotFound:
      return "NotFound";
    case StatusCode::kCorruption:
      return "Corruption";
    case StatusCode::kIOError:
      return "IOError";
    case StatusCode::kBusy:
      return "Busy";
    case StatusCode::kNotSupported:
      return "NotSupported";
    case StatusCode::kInternal:
      return "Internal";
    case StatusCode::kCancelled:
      return "Cancelled";
  }
  return "Unknown";
}

Status::Status(StatusCode code, std::string_view place, std::string_view fault) {
  if (code == StatusCode::kOk) return;
  auto state = std::make_unique<State>();
  state->code = code;
  state->message.reserve(place.size() + fault.size() + 2);
  state->message.append(place);
  if (!place.empty() && !fault.empty()) state->message.append(": ");
  state->message.append(fault);
  state_ = std::move(state);
}

Status::Status(const Status& other)
    : state_(other.state_ ? std::make_unique<State>(*other.state_) : nullptr) {}

Status& Status::operator=(const Status& other) {
  if (this != &other) state_ = other.state_ ? std::make_unique<State>(*other.state_) : nullptr;
  return *this;
}

std::string Status::ToString() const {
  if (ok()) return "OK";
  std::string out(StatusCodeName(code()));
  out.append(": ");
  out.append(state_->message);
  return out;
}

Status Status::WithContext(std::string_view context) const {
  if (ok()) return Status();
  return Status(code(), context, state_->message);
}

namespace internal {

void DieOnBadResultAccess(const Status& status) {
  std::fprintf(stderr, "mocapdb: value() of a failed Result: %s\n", status.ToString().c_str());
  std::abort();
}

void DieOnFailedCheck(const char* file, int line, const char* condition, std::string_view message) {
  std::fprintf(stderr, "mocapdb: %s:%d: check failed: %s: %.*s\n", file, line, condition,
               static_cast<int>(message.size()), message.data());
  std::abort();
}

}  // namespace internal
}  // namespace mocapdb
