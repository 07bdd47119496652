// File: cli/exit_codes.h
//
// The one table from outcomes to process exit statuses (house rule 9). Scripts rely on these
// values: never renumber.
#ifndef MOCAPDB_CLI_EXIT_CODES_H_
#define MOCAPDB_CLI_EXIT_CODES_H_

#include "model/status.h"

namespace mocapdb::cli {

inline constexpr int kExitOk = 0;
inline constexpr int kExitSomeFailed = 1;       // a batch command finished, but some items failed
inline constexpr int kExitUsage = 2;            // bad command line (CLI11's own errors)
inline constexpr int kExitInvalidArgument = 3;  // bad input file, value or SQL
inline constexpr int kExitNotFound = 4;         // no such file, archive, motion or joint
inline constexpr int kExitCorruption = 5;       // a damaged archive or stored blob
inline constexpr int kExitIOError = 6;          // the OS or SQLite could not read or write
inline constexpr int kExitBusy = 7;             // the archive is locked by another writer
inline constexpr int kExitNotSupported = 8;     // valid input this version cannot handle
inline constexpr int kExitCancelled = 9;        // stopped on request (a cancelled query)
inline constexpr int kExitInternal = 70;        // a bug in mocapdb (EX_SOFTWARE)

// The exit status for an error Status (kExitOk for OK).
int ExitCodeFor(const Status& status);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_EXIT_CODES_H_
