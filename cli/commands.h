// File: cli/commands.h
//
// Every mocapdb command as a plain function over a plain options struct, so that main.cc alone
// knows CLI11 and tests can run commands directly. Each Run* prints its result (table or JSON)
// and returns the process exit status (cli/exit_codes.h); errors are printed to standard error
// as "mocapdb: <message>".
#ifndef MOCAPDB_CLI_COMMANDS_H_
#define MOCAPDB_CLI_COMMANDS_H_

#include <string>
#include <vector>

#include "cli/prepare_flags.h"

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
  std::string format = "bvh";  // bvh | csv | json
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

// Prints "mocapdb: <message>" to standard error.
void PrintError(const std::string& message);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_COMMANDS_H_
