// The search options and the query clip of `mocapdb query`'s flags, for one archive and for a
// shard list alike (cli/query_command.cc, cli/sharded_commands.cc).
#ifndef MOCAPDB_CLI_QUERY_OPTIONS_H_
#define MOCAPDB_CLI_QUERY_OPTIONS_H_

#include "cli/commands.h"
#include "model/motion.h"
#include "model/status.h"
#include "search/query.h"

namespace mocapdb::cli {

// Checks the flags that need no archive and maps them: InvalidArgument naming the flag for
// -k below 1, --candidates below 0, an unknown --measure (from engine::ParseMeasure), or
// neither or both of CLIP and --id.
Result<search::QueryOptions> SearchOptionsOf(const QueryOptions& options);

// The query clip of `query CLIP [--frames A:B]`: the file read, cut to --frames when given;
// `*first_frame` is where the cut starts in the file's frames (0 without --frames). The
// reader's errors, and InvalidArgument naming --frames for a range outside the clip.
Result<Motion> ReadQueryClip(const QueryOptions& options, int* first_frame);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_QUERY_OPTIONS_H_
