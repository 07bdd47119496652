// A parse in a child process with memory and time limits: see isolated_parse.h.
#include "importers/isolated_parse.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>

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

// The exit code of a child whose parse ran out of memory (bad_alloc).
constexpr int kOutOfMemoryExit = 3;

#ifndef MOCAPDB_ASAN
// The child's address space now, bytes (first field of /proc/self/statm, in pages).
long long AddressSpaceBytes() {
  FILE* statm = std::fopen("/proc/self/statm", "r");
  if (statm == nullptr) return 0;
  long long pages = 0;
  if (std::fscanf(statm, "%lld", &pages) != 1) pages = 0;
  std::fclose(statm);
  return pages * sysconf(_SC_PAGESIZE);
}
#endif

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

// The test hook of the header comment; acts only in the child.
void RunTestFault(std::string_view source_name) {
  const char* env = std::getenv("MOCAPDB_TEST_CHILD_FAULT");
  if (env == nullptr) return;
  std::string_view fault(env);
  const size_t colon = fault.find(':');
  if (colon != std::string_view::npos) {
    if (source_name.find(fault.substr(colon + 1)) == std::string_view::npos) return;
    fault = fault.substr(0, colon);
  }
  if (fault == "crash") std::abort();
  if (fault == "hang") {
    while (true) ::pause();
  }
  if (fault == "allocate") {
    while (true) {
      char* block = new char[64 << 20];
      std::memset(block, 1, 64 << 20);  // touch it, so it is really taken
    }
  }
}

[[noreturn]] void RunChild(const std::function<Result<std::vector<Motion>>()>& parse,
                           std::string_view source_name, const IsolationOptions& options,
                           int out_fd) {
  ::prctl(PR_SET_PDEATHSIG, SIGKILL);
#ifndef MOCAPDB_ASAN
  const long long budget = static_cast<long long>(options.memory_mb) << 20;
  const rlimit limit{static_cast<rlim_t>(AddressSpaceBytes() + budget),
                     static_cast<rlim_t>(AddressSpaceBytes() + budget)};
  ::setrlimit(RLIMIT_AS, &limit);
#else
  (void)options;
#endif
  int code = 0;
  try {
    RunTestFault(source_name);
    const Result<std::vector<Motion>> result = parse();
    if (!WriteAll(out_fd, internal::EncodeMotions(result))) code = 1;
  } catch (const std::bad_alloc&) {
    code = kOutOfMemoryExit;
  } catch (const std::exception& e) {
    const Result<std::vector<Motion>> error =
        Status::Internal(source_name, std::string("unexpected error in the parser: ") + e.what());
    if (!WriteAll(out_fd, internal::EncodeMotions(error))) code = 1;
  } catch (...) {
    const Result<std::vector<Motion>> error =
        Status::Internal(source_name, "unexpected error in the parser (not a std::exception)");
    if (!WriteAll(out_fd, internal::EncodeMotions(error))) code = 1;
  }
  ::_exit(code);
}

std::string FormatSeconds(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", s);
  return text;
}

}  // namespace

Result<std::vector<Motion>> ParseIsolated(const std::function<Result<std::vector<Motion>>()>& parse,
                                          std::string_view source_name,
                                          const IsolationOptions& options) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    return Status::IOError(source_name, std::string("pipe: ") + std::strerror(errno));
  }
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    return Status::IOError(source_name, std::string("fork: ") + std::strerror(err));
  }
  if (pid == 0) {
    ::close(fds[0]);
    RunChild(parse, source_name, options, fds[1]);
  }
  ::close(fds[1]);
  const auto deadline =
      std::chrono::steady_clock::now() + std::chrono::duration<double>(options.time_limit_s);
  std::string bytes;
  bool timed_out = false;
  char buffer[1 << 16];
  while (true) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int ready = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (ready < 0 && errno != EINTR) break;
    if (ready <= 0) continue;
    const ssize_t n = ::read(fds[0], buffer, sizeof(buffer));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;  // end of file: the child exited or closed its end
    bytes.append(buffer, static_cast<size_t>(n));
  }
  ::close(fds[0]);
  if (timed_out) ::kill(pid, SIGKILL);
  int wstatus = 0;
  while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
  }
  if (timed_out) {
    return Status::InvalidArgument(source_name, "the parser took longer than " +
                                                    FormatSeconds(options.time_limit_s) +
                                                    " s and was stopped");
  }
  if (WIFSIGNALED(wstatus)) {
    const int sig = WTERMSIG(wstatus);
    return Status::InvalidArgument(source_name, "the parser crashed (signal " +
                                                    std::to_string(sig) + ", " + strsignal(sig) +
                                                    "); nothing of the file was imported");
  }
  if (WIFEXITED(wstatus) && WEXITSTATUS(wstatus) == kOutOfMemoryExit) {
    return Status::InvalidArgument(source_name, "the parser ran out of memory (limit " +
                                                    std::to_string(options.memory_mb) + " MB)");
  }
  return internal::DecodeMotions(bytes, source_name);
}

}  // namespace mocapdb
