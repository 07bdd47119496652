// File: cli/commands.h
//
// Every mocapdb command as a plain function over a plain options struct, so that main.cc alone
// knows CLI11 and tests can run commands directly. Each Run* prints its result (table or JSON)
// and returns the process exit status (cli/exit_codes.h); errors are printed to standard error
// as "mocapdb: <message>".
#ifndef MOCAPDB_CLI_COMMANDS_H_
#define MOCAPDB_CLI_COMMANDS_H_

#include <cstdint>
#include <string>
#include <vector>

#include "cli/prepare_flags.h"
#include "importers/motion_files.h"

namespace mocapdb::cli {

// Flags every command that prints a result shares.
struct OutputOptions {
  bool json = false;   // JSON on standard output (or into `out`) instead of a table
  std::string out;     // -o/--out FILE; empty = standard output
  bool quiet = false;  // no progress bar, no summary line on standard error
};

struct ImportOptions {
  std::string archive;
  std::vector<std::string> paths;  // files or folders (recursive)
  std::string labels_pattern;      // --labels '{dataset}_{content}_{style}_{take}'
  std::vector<std::string> tags;   // --tag key=value (applied to every file)
  bool sidecars = true;            // labels from NAME.json beside a file (--no-sidecar)
  int jobs = 0;                    // parsing threads; 0 = all cores
  ParseOptions parse;              // --fps (AMC frame rate), --asf (AMC skeleton file)
  OutputOptions output;
};
int RunImport(const ImportOptions& options);

struct ListOptions {
  std::string archive;
  std::string where;  // SQL filter over fields and labels
  OutputOptions output;
};
int RunList(const ListOptions& options);

struct InfoOptions {
  std::string archive;
  std::string motion;  // id or name
  OutputOptions output;
};
int RunInfo(const InfoOptions& options);

struct RemoveOptions {
  std::string archive;
  std::vector<std::string> motions;  // ids or names
  OutputOptions output;
};
int RunRemove(const RemoveOptions& options);

struct ExportOptions {
  std::string archive;
  std::string motion;          // id or name
  std::string format = "bvh";  // bvh | csv | json | fbx | gltf | glb
  std::string frames;          // "A:B" (0-based, inclusive; either side may be empty)
  std::string out;             // --out FILE; empty = standard output
};
int RunExport(const ExportOptions& options);

struct DemoDataOptions {
  std::string folder;  // where the BVH files go (created)
  unsigned seed = 1;
  int takes = 2;  // takes per content and style
  OutputOptions output;
};
int RunDemoData(const DemoDataOptions& options);

struct CompareOptions {
  std::string a, b;                // BVH files, or stored motions (id or name) with --db
  std::string archive;             // --db DB: where stored motions are looked up
  std::string measure = "all";     // altk | dtw | amss | all
  bool partial = false;            // best segment of the longer motion
  int slide = 0;                   // > 0: the paper's sliding window with this slide (frames);
                                   // 0: subsequence alignment
  bool path = false;               // include the alignment path
  std::string frames_a, frames_b;  // --frames / --frames-b A:B
  PrepareFlags prepare;
  OutputOptions output;
};
int RunCompare(const CompareOptions& options);

// `mocapdb query DB CLIP`: the most similar stored motions (or segments) to a clip.
struct QueryOptions {
  std::string archive;
  std::string clip;    // a motion file; empty with --id
  int64_t id = 0;      // --id ID: a stored motion as the query (excluded from results)
  std::string frames;  // --frames A:B of the query
  std::string measure = "altk";
  int k = 10;
  std::string where;     // SQL filter, as for list
  bool partial = false;  // best segment of each motion
  int slide = 0;         // > 0: the paper's sliding window; 0: subsequence alignment
  int candidates = 0;    // coarse candidates; 0 = search::DefaultCandidates
  bool exact = false;    // rerank everything passing the filter
  bool path = false;     // include alignment paths
  bool reindex = false;  // reindex first when the archive lacks current sequences
  OutputOptions output;
  int shard = -1;               // a sharded archive (NAME.shards): --id's shard (0-based)
  bool partial_shards = false;  // a sharded archive: answer from the shards that answer
};
int RunQuery(const QueryOptions& options);
// The sharded path of query and import (cli/sharded_commands.cc; storage/shard_set.h): DB names
// a shard list.
int RunShardedQuery(const QueryOptions& options);
int RunShardedImport(const ImportOptions& options);

// `mocapdb rebalance NAME.shards` (cli/sharded_commands.cc; docs/scale.md "Rebalancing"): moves
// every motion of the listed shards that is not on the shard its content hash maps to (after a
// shard was appended to the list) onto that shard, one motion at a time: a copy on the target
// (Archive::Put of the loaded motion with its content hash, labels and prepared row, then its
// suggested labels), then its removal from the old shard. A motion already on the target (a pass
// stopped between the two) is only removed from the old one. --dry-run counts without writing.
struct RebalanceOptions {
  std::string shards;    // NAME.shards
  bool dry_run = false;  // --dry-run
  OutputOptions output;
};
int RunRebalance(const RebalanceOptions& options);

// `mocapdb suggest DB --label KEY [--where SQL] [-k 10] [--apply [--min-confidence C]]`: the
// value of KEY the k nearest motions with a given KEY vote for (search/label_vote.h), for each
// motion lacking it (or passing --where); --apply stores those with confidence >= C as
// suggested labels in one transaction. --calibrate: leave-one-out over the motions with a given
// KEY (and passing --where): precision and coverage per confidence threshold, and with
// --folds KEY2 the threshold chosen on the other folds' motions, reported on each fold's own.
struct SuggestOptions {
  std::string archive;
  std::string label;  // --label KEY
  std::string where;
  int k = 10;
  std::string measure = "altk";
  bool apply = false;
  double min_confidence = -1;  // --min-confidence; < 0 = kDefaultMinConfidence (suggest_command.cc)
  bool calibrate = false;
  std::string folds;               // --folds KEY2 (with --calibrate)
  double target_precision = 0.95;  // --target-precision (with --folds)
  std::string rule = "lower";      // --rule lower|point (with --folds): search::ThresholdRule
  std::string plot;                // --plot FILE.png|svg (with --calibrate): the curves
  int jobs = 0;
  OutputOptions output;
};
int RunSuggest(const SuggestOptions& options);

// `mocapdb config DB [flags]`: shows the current search configuration, or sets a new one.
struct ConfigOptions {
  std::string archive;
  PrepareFlags prepare;
  std::string summary;  // "", "paa" or "statistics"
  int segments = 0;     // PAA segments; 0 = keep
  bool set = false;     // any preparation or summary flag given (main.cc decides)
  bool reset = false;   // --default: back to the default configuration
  OutputOptions output;
};
int RunConfig(const ConfigOptions& options);

// `mocapdb reindex DB`: prepares what the current configuration lacks, rebuilds the index.
struct ReindexOptions {
  std::string archive;
  int jobs = 0;  // preparation threads; 0 = all cores
  OutputOptions output;
};
int RunReindex(const ReindexOptions& options);

// `mocapdb check DB`: verifies the archive (storage/archive_check.h) and prints its findings, a
// table or --json. Exit 0 when healthy (warnings allowed), 5 when any finding is an error; other
// exit statuses when the archive cannot be opened. Read-only: never modifies the archive.
struct CheckOptions {
  std::string archive;
  bool quick = false;    // --quick: decode preparations, do not re-prepare each motion
  bool sources = false;  // --sources: re-hash source files that still exist
  OutputOptions output;
};
int RunCheck(const CheckOptions& options);

// `mocapdb sql DB "SELECT ..."`: runs SQL against the archive with the similarity functions of
// sql/sqlite_functions.h loaded. Read-only unless --write (the connection is opened read-only, so
// a typo cannot change the archive). Every statement runs in order; each that returns columns is
// printed: a table by default, --csv (RFC 4180, header row), or --json (an array of row objects,
// one array per such statement, as `sqlite3 -json` does). SQL errors print SQLite's message and
// exit 3 (a write refused without --write says so); a busy archive exits 7.
struct SqlOptions {
  std::string archive;
  std::string sql;
  bool csv = false;
  bool write = false;
  OutputOptions output;
};
int RunSql(const SqlOptions& options);

// `mocapdb eval DB --label KEY`: the paper's experiments (engine/evaluation.h) on every motion of
// the archive that has label KEY, prepared with the preparation flags, per measure; Experiment 1
// with the ranked-list measures of engine/ranking.h. --sweep FILE runs every configuration of
// the file (cli/sweep.h) on motions parsed once; --folds KEY chooses among them on folds of KEY
// and reports the choice on the held-out folds (the protocol of engine/ranking.h).
struct EvalOptions {
  std::string archive;
  std::string label;                       // --label KEY (required), e.g. "content"
  std::string measures = "altk,dtw,amss";  // --measure: comma-separated
  std::string experiment = "loo";          // loo (Experiment 1) | composite (Experiment 2)
  int composites = 30;                     // --composites N
  unsigned long long seed = 1;             // --seed S for the composites
  int seeds = 1;                           // --seeds N: Experiment 2 with seeds S .. S + N - 1
  int slide = 20;                          // --slide S: sliding window (paper: 20); 0 = the
                                           // subsequence alignment
  int threads = 0;                         // -j/--jobs; 0 = all cores
  bool mistakes = false;                   // --mistakes: list every wrong answer (text output)
  int resamples = 1000;                    // --resamples B: bootstrap resamples of the intervals
  unsigned long long bootstrap_seed = 1;   // --bootstrap-seed S
  std::string sweep;                       // --sweep FILE: configurations (cli/sweep.h)
  std::string folds;                       // --folds KEY: choose on folds (engine/ranking.h)
  int fold_count = 0;                      // --fold-count N: 0 = one fold per value of KEY
  PrepareFlags prepare;
  OutputOptions output;
};
int RunEval(const EvalOptions& options);

// `mocapdb serve DB`: the browser view (cli/web_server.h, cli/web_api.h) on
// http://HOST:PORT/ until SIGINT or SIGTERM. Prints "mocapdb: serving DB on URL" to standard
// error once it listens. Read-only unless --write (then uploads may be imported). A host other
// than the loopback needs --tokens FILE (cli/tokens.h), reloaded on SIGHUP; --tls-cert and
// --tls-key serve HTTPS. One request log line per request on standard error.
struct ServeOptions {
  std::string archive;
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port
  std::string web_dir;
  bool write = false;
  double max_upload_mb = 16;
  std::string tokens;             // --tokens FILE; empty: no authentication (loopback only)
  std::string tls_cert, tls_key;  // --tls-cert, --tls-key
  std::string cors_origin;        // --cors-origin: the one other origin allowed
  int query_sessions = 2;         // --query-sessions: queries at once
  int browse_sessions = 2;        // --browse-sessions: listings at once
  int query_threads = 1;          // --query-threads: threads of one query (0 = all cores)
  double max_query_seconds = 30;  // --max-query-seconds
  int max_k = 1000;               // --max-k
  int max_query_frames = 20000;   // --max-query-frames
  bool quiet = false;             // --no-request-log
};
int RunServe(const ServeOptions& options);

// `mocapdb render DB --query ID|CLIP --match ID -o FILE.png|svg`: the browser view's pictures
// without a browser (cli/pictures.h): a strip of key poses of the query above the poses of the
// match they are aligned with, and the local matrix with the alignment path.
struct RenderOptions {
  std::string archive;
  std::string query;   // a stored motion's id or name, or a motion file
  std::string frames;  // --frames A:B of the query
  std::string match;   // a stored motion's id or name; empty: the query's best match
  std::string measure = "altk";
  bool partial = false;
  int slide = 0;
  std::string what = "both";  // poses | matrix | both
  int poses = 8;              // key poses in the strip
  int width = 1200;           // picture width in pixels (SVG: user units)
  std::string out;            // FILE.png or FILE.svg (required)
};
int RunRender(const RenderOptions& options);

// Prints "mocapdb: <message>" to standard error.
void PrintError(const std::string& message);

// How a command ends on an error: prints the status's message as PrintError does and returns
// its exit status from the one table (exit_codes.h: ExitCodeFor), e.g.
// `if (!archive.ok()) return Fail(archive.status());`. REQUIRES !status.ok() (an OK status
// would print "mocapdb: " and return kExitOk). Thread-safe as fprintf is.
int Fail(const Status& status);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_COMMANDS_H_
