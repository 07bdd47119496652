// Status code -> exit status (exit_codes.h), and PrintError and Fail (commands.h): the one place
// a command prints an error.
#include "cli/exit_codes.h"

#include <cstdio>
#include <string>

#include "cli/commands.h"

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
    case StatusCode::kCancelled:
      return kExitCancelled;
  }
  return kExitInternal;
}

void PrintError(const std::string& message) {
  std::fprintf(stderr, "mocapdb: %s\n", message.c_str());
}

int Fail(const Status& status) {
  PrintError(std::string(status.message()));
  return ExitCodeFor(status);
}

}  // namespace mocapdb::cli
