// The search options of `mocapdb query`'s flags, for one archive and for a shard list alike
// (cli/query_command.cc, cli/sharded_commands.cc).
#ifndef MOCAPDB_CLI_QUERY_OPTIONS_H_
#define MOCAPDB_CLI_QUERY_OPTIONS_H_

#include "cli/commands.h"
#include "model/status.h"
#include "search/query.h"

namespace mocapdb::cli {

// Checks the flags that need no archive and maps them: InvalidArgument naming the flag for
// -k below 1, --candidates below 0, an unknown --measure (from engine::ParseMeasure), or
// neither or both of CLIP and --id.
Result<search::QueryOptions> SearchOptionsOf(const QueryOptions& options);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_QUERY_OPTIONS_H_
