// mocapdb-scene-parse: the helper program that parses one FBX, glTF or Collada file through
// assimp on behalf of ParseSceneIsolated (isolated_parse.h, issue 19). Started by posix_spawn,
// never by hand in normal use:
//
//   mocapdb-scene-parse --source PATH [--fps HZ] [--external-files 0|1] [--memory-mb MB]
//                       [--parent-pid PID]  < scene bytes  > motion_wire bytes
//
// Reads the scene's bytes from standard input (the file itself is never opened: the parent
// already holds its bytes; a .gltf's buffers are read beside PATH when --external-files is 1),
// runs ParseScene (assimp_reader.h) and writes its result, motions or error, to standard output
// in the layout of internal/motion_wire.h. Before reading, it limits its own address space to
// what it holds at start plus --memory-mb (RLIMIT_AS; not under AddressSanitizer, whose shadow
// memory is terabytes of address space), turns core dumps off and asks the kernel to kill it when
// the thread that started it dies (PR_SET_PDEATHSIG; --parent-pid closes the race with a parent
// that died before that call). The parent enforces the time limit (it kills the helper).
//
// Exit status: 0 when a result (OK or an error) was written; 3 when the parse ran out of memory
// (std::bad_alloc); 2 for a bad command line (the message on standard error); 1 when standard
// input or output failed. A crash is the signal that ended it.
//
// Test hook: MOCAPDB_TEST_CHILD_FAULT=FAULT[:PART] (only for a --source containing PART, when
// given) makes it, before parsing: crash (abort), hang (sleep forever), allocate (without bound),
// throw (a std::runtime_error from the parse), exit (exit 0 writing nothing) or truncate (write
// the first half of the result). For the tests only (tests/importers/isolated_parse_test.cc,
// tests/cli).
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "importers/assimp_reader.h"
#include "importers/internal/motion_wire.h"

#if defined(__SANITIZE_ADDRESS__)
#define MOCAPDB_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define MOCAPDB_ASAN 1
#endif
#endif

namespace mocapdb {
namespace {

constexpr int kWriteFailedExit = 1;
constexpr int kUsageExit = 2;
constexpr int kOutOfMemoryExit = 3;  // isolated_parse.cc maps it to "ran out of memory"

struct Request {
  std::string source;
  SceneParseOptions scene;
  long memory_mb = 4096;
  long parent_pid = 0;
};

[[noreturn]] void Usage(const std::string& why) {
  std::fprintf(stderr,
               "mocapdb-scene-parse: %s\nusage: mocapdb-scene-parse --source PATH [--fps HZ] "
               "[--external-files 0|1] [--memory-mb MB] [--parent-pid PID] < scene > result\n",
               why.c_str());
  std::exit(kUsageExit);
}

Request ParseArguments(int argc, char** argv) {
  Request request;
  bool have_source = false;
  for (int i = 1; i < argc; ++i) {
    const std::string_view flag(argv[i]);
    if (i + 1 >= argc) Usage("missing the value of " + std::string(flag));
    const char* value = argv[++i];
    char* end = nullptr;
    errno = 0;
    if (flag == "--source") {
      request.source = value;
      have_source = true;
      continue;
    }
    if (flag == "--fps") {
      request.scene.frame_rate_hz = std::strtod(value, &end);
    } else if (flag == "--external-files") {
      request.scene.external_files = std::strtol(value, &end, 10) != 0;
    } else if (flag == "--memory-mb") {
      request.memory_mb = std::strtol(value, &end, 10);
    } else if (flag == "--parent-pid") {
      request.parent_pid = std::strtol(value, &end, 10);
    } else {
      Usage("unknown flag " + std::string(flag));
    }
    if (errno != 0 || end == value || *end != '\0') {
      Usage("bad value '" + std::string(value) + "' of " + std::string(flag));
    }
  }
  if (!have_source) Usage("--source is required");
  return request;
}

#ifndef MOCAPDB_ASAN
// This process's address space now, bytes (first field of /proc/self/statm, in pages).
long long AddressSpaceBytes() {
  FILE* statm = std::fopen("/proc/self/statm", "r");
  if (statm == nullptr) return 0;
  long long pages = 0;
  if (std::fscanf(statm, "%lld", &pages) != 1) pages = 0;
  std::fclose(statm);
  return pages * sysconf(_SC_PAGESIZE);
}
#endif

void LimitSelf(const Request& request) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
  if (request.parent_pid != 0 && ::getppid() != static_cast<pid_t>(request.parent_pid)) {
    std::_Exit(kWriteFailedExit);  // the parent died before the call above: nobody reads
  }
  const rlimit no_core{0, 0};
  ::setrlimit(RLIMIT_CORE, &no_core);
#ifndef MOCAPDB_ASAN
  const long long limit = AddressSpaceBytes() + (static_cast<long long>(request.memory_mb) << 20);
  const rlimit as{static_cast<rlim_t>(limit), static_cast<rlim_t>(limit)};
  ::setrlimit(RLIMIT_AS, &as);
#endif
}

bool ReadAll(int fd, std::string* out) {
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return false;
    if (n == 0) return true;
    out->append(buffer, static_cast<size_t>(n));
  }
}

bool WriteAll(int fd, std::string_view bytes) {
  while (!bytes.empty()) {
    const ssize_t n = ::write(fd, bytes.data(), bytes.size());
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    bytes.remove_prefix(static_cast<size_t>(n));
  }
  return true;
}

// The test hook of the header comment: the fault asked for this source, "" for none.
std::string_view TestFault(std::string_view source) {
  const char* env = std::getenv("MOCAPDB_TEST_CHILD_FAULT");
  if (env == nullptr) return {};
  std::string_view fault(env);
  const size_t colon = fault.find(':');
  if (colon != std::string_view::npos) {
    if (source.find(fault.substr(colon + 1)) == std::string_view::npos) return {};
    fault = fault.substr(0, colon);
  }
  return fault;
}

// Runs the faults that act before the parse (all but truncate).
void RunTestFault(std::string_view fault) {
  if (fault == "crash") std::abort();
  if (fault == "hang") {
    while (true) ::pause();
  }
  if (fault == "allocate") {
    std::vector<char*> blocks;
    while (true) {
      blocks.push_back(new char[64 << 20]);
      std::memset(blocks.back(), 1, 64 << 20);  // touch it, so it is really taken
    }
  }
  if (fault == "throw") throw std::runtime_error("boom (test hook)");
  if (fault == "exit") std::_Exit(0);
}

int Run(int argc, char** argv) {
  const Request request = ParseArguments(argc, argv);
  LimitSelf(request);
  const std::string_view fault = TestFault(request.source);
  std::string encoded;
  try {
    std::string bytes;
    if (!ReadAll(STDIN_FILENO, &bytes)) {
      std::fprintf(stderr, "mocapdb-scene-parse: %s: reading standard input: %s\n",
                   request.source.c_str(), std::strerror(errno));
      return kWriteFailedExit;
    }
    RunTestFault(fault);
    encoded = internal::EncodeMotions(ParseScene(bytes, request.source, request.scene));
  } catch (const std::bad_alloc&) {
    return kOutOfMemoryExit;
  } catch (const std::exception& e) {
    encoded = internal::EncodeMotions(Status::Internal(
        request.source, std::string("unexpected error in the parser: ") + e.what()));
  } catch (...) {
    encoded = internal::EncodeMotions(
        Status::Internal(request.source, "unexpected error in the parser (not a std::exception)"));
  }
  if (fault == "truncate") encoded.resize(encoded.size() / 2);
  return WriteAll(STDOUT_FILENO, encoded) ? 0 : kWriteFailedExit;
}

}  // namespace
}  // namespace mocapdb

int main(int argc, char** argv) { return mocapdb::Run(argc, argv); }
