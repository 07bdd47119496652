// Status code -> exit status: see exit_codes.h.
#include "cli/exit_codes.h"

namespace mocapdb::cli {

int ExitCodeFor(const Status& status) {
  switch (status.code()) {
    case StatusCode::kOk:
      return kExitOk;
    case StatusCode::kInvalidArgument:
      return kExitInvalidArgument;
    case StatusCode::kNotFound:
      return kExitNotFound;
    case StatusCode::kCorruption:
      return kExitCorruption;
    case StatusCode::kIOError:
      return kExitIOError;
    case StatusCode::kBusy:
      return kExitBusy;
    case StatusCode::kNotSupported:
      return kExitNotSupported;
    case StatusCode::kInternal:
      return kExitInternal;
  }
  return kExitInternal;
}

}  // namespace mocapdb::cli
