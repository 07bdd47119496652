// File: importers/isolated_parse.h
//
// Running a parser we do not trust in a child process (issue 19). assimp is a large parser with
// a long history of crashes, hangs and runaway allocations on malformed files; whatever it does
// with one file must fail that file alone, never the batch, the server or the archive. So the
// parse runs in a fork()ed child with a memory limit (RLIMIT_AS: the child's address space at the
// fork plus IsolationOptions::memory_mb) and a wall-clock limit (the parent kills it), and the
// result comes back over a pipe (internal/motion_wire.h). The child never returns into the
// caller's code: it calls only the parser, writes, and _exit()s (no destructors, no atexit
// handlers, no SQLite), and dies with its parent (PR_SET_PDEATHSIG).
//
// Why fork without exec: the parser and its result types are already in this process, and a
// helper executable would have to be found on disk by every program that imports (the CLI, the
// server, the tests, the fuzz targets). glibc makes malloc safe in the child of a multi-threaded
// parent; the child uses no other lock a worker thread could hold (no logger, no iostreams).
//
// Under AddressSanitizer the memory limit is not set (its shadow memory is terabytes of address
// space); the time limit and the crash isolation still hold.
//
// Test hook (tests/importers/isolated_parse_test.cc, tests/cli): the environment variable
// MOCAPDB_TEST_CHILD_FAULT=crash|hang|allocate[:PART] makes the child abort, sleep forever or
// allocate without bound before parsing (only for sources whose name contains PART, when given).
// It exists for the tests only and acts in the child only.
//
// Thread-safe: concurrent calls fork concurrent children.
#ifndef MOCAPDB_IMPORTERS_ISOLATED_PARSE_H_
#define MOCAPDB_IMPORTERS_ISOLATED_PARSE_H_

#include <functional>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Limits of one isolated parse.
struct IsolationOptions {
  // Address space the child may add to what it inherits, MB. Default 4096: a 100 MB FBX parses
  // in well under 1 GB; a runaway allocation ends in bad_alloc or a kill instead of swapping.
  long memory_mb = 4096;
  // Wall-clock limit of the child, seconds. Default 120 (a 100 MB FBX parses in a few seconds).
  double time_limit_s = 120;
};

// Runs `parse` in a child process and returns its result. Errors, each naming `source_name`:
//  - whatever `parse` returned;
//  - Internal "<source>: unexpected error in the parser: <what>" for an exception it threw;
//  - InvalidArgument "<source>: the parser ran out of memory (limit 4096 MB)" when it exhausted
//    the memory limit;
//  - InvalidArgument "<source>: the parser crashed (signal 11, Segmentation fault); nothing of
//    the file was imported" when the child died by a signal;
//  - InvalidArgument "<source>: the parser took longer than 120 s and was stopped";
//  - Corruption when the child's result is cut short; IOError when pipe() or fork() fail.
// Cost: one fork (copy-on-write) plus `parse`, plus copying the motions through a pipe.
Result<std::vector<Motion>> ParseIsolated(const std::function<Result<std::vector<Motion>>()>& parse,
                                          std::string_view source_name,
                                          const IsolationOptions& options = {});

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_ISOLATED_PARSE_H_
