// File: importers/isolated_parse.h
//
// Parsing FBX, glTF and Collada, bytes we do not trust, in a separate process (issue 19). assimp
// is a large parser with a long history of crashes, hangs and runaway allocations on malformed
// files; whatever it does with one file must fail that file alone, never the batch, the server
// or the archive. So the parse runs in the helper program mocapdb-scene-parse
// (scene_parse_main.cc), started by posix_spawn (a fresh program: nothing of this process's
// threads, locks or heap is carried into it, unlike a fork without exec, whose child may block
// forever on a lock a worker thread held at the fork). The file's bytes reach its standard input
// through an anonymous memory file (memfd); it limits its own address space (RLIMIT_AS: what it
// holds at start plus IsolationOptions::memory_mb) and writes the result to a pipe
// (internal/motion_wire.h); this process kills it at the wall-clock limit. It dies with the
// thread that started it (PR_SET_PDEATHSIG).
//
// Finding the helper (FindSceneParseHelper): $MOCAPDB_SCENE_PARSE_HELPER when set; else
// mocapdb-scene-parse in the folder of the running executable (/proc/self/exe: an installed
// mocapdb, or a build tree's cli/); else in the folder of the shared object holding this code
// (dladdr: the Python extension module, beside which python/setup.py installs the helper); else
// the installed one (<prefix>/bin); else the one of the build tree this library was built in
// (the tests, benchmarks and fuzz replays). The first that exists is taken.
//
// Under AddressSanitizer the memory limit is not set (its shadow memory is terabytes of address
// space); the time limit and the crash isolation still hold.
//
// Test hook (tests/importers/isolated_parse_test.cc, tests/cli): the environment variable
// MOCAPDB_TEST_CHILD_FAULT=crash|hang|allocate|throw|exit|truncate[:PART] makes the helper fail
// that way (only for sources whose name contains PART, when given); see scene_parse_main.cc. It
// exists for the tests only and acts in the helper only (which inherits the environment).
//
// Thread-safe: concurrent calls start concurrent helpers (posix_spawn is safe in a
// multi-threaded process). Do not change the environment while a call runs.
#ifndef MOCAPDB_IMPORTERS_ISOLATED_PARSE_H_
#define MOCAPDB_IMPORTERS_ISOLATED_PARSE_H_

#include <filesystem>
#include <string_view>
#include <vector>

#include "importers/assimp_reader.h"
#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Limits of one isolated parse.
struct IsolationOptions {
  // Address space the helper may add to what it holds at start, MB. Default 4096: a 100 MB FBX
  // parses in well under 1 GB; a runaway allocation ends in bad_alloc instead of swapping.
  long memory_mb = 4096;
  // Wall-clock limit of the helper, seconds. Default 120 (a 100 MB FBX parses in a few seconds).
  double time_limit_s = 120;
  // The helper program; empty (the default): FindSceneParseHelper().
  std::filesystem::path helper{};
};

// The helper program, looked for as the header comment says. NotFound "mocapdb-scene-parse:
// the helper program that parses FBX, glTF and Collada is missing (looked for ...); install it
// beside mocapdb or set MOCAPDB_SCENE_PARSE_HELPER" naming every place tried. Cost: a few stat
// calls.
Result<std::filesystem::path> FindSceneParseHelper();

// ParseScene(bytes, source_name, scene) (assimp_reader.h) run in the helper program, and its
// result. Errors, each naming `source_name`:
//  - whatever ParseScene returned;
//  - Internal "<source>: unexpected error in the parser: <what>" for an exception it threw;
//  - InvalidArgument "<source>: the parser ran out of memory (limit 4096 MB)" when it exhausted
//    the memory limit;
//  - InvalidArgument "<source>: the parser crashed (signal 11, Segmentation fault); nothing of
//    the file was imported" when the helper died by a signal;
//  - InvalidArgument "<source>: the parser took longer than 120 s and was stopped";
//  - InvalidArgument "<source>: the parser failed (exit status 1: <its first message line>);
//    nothing of the file was imported" for another exit without a result (a sanitizer report);
//  - Corruption "<source>: the parsing child sent N bytes ..." when its result is cut short;
//  - NotFound (FindSceneParseHelper's, prefixed by the source) when the helper is missing;
//    IOError when memfd_create, pipe or posix_spawn fail.
// Cost: one process start (a few ms) plus the parse, plus copying the bytes into the memory file
// and the motions through a pipe.
Result<std::vector<Motion>> ParseSceneIsolated(std::string_view bytes, std::string_view source_name,
                                               const SceneParseOptions& scene = {},
                                               const IsolationOptions& options = {});

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_ISOLATED_PARSE_H_
