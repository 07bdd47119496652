// FBX, glTF and Collada parsed in the helper program mocapdb-scene-parse with memory and time
// limits: see isolated_parse.h.
#include "importers/isolated_parse.h"

#include <dlfcn.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <system_error>
#include <thread>

#include "importers/internal/motion_wire.h"

extern char** environ;

namespace mocapdb {
namespace fs = std::filesystem;
namespace {

constexpr char kHelperName[] = "mocapdb-scene-parse";
constexpr char kHelperVariable[] = "MOCAPDB_SCENE_PARSE_HELPER";
// The helper's exit status when the parse ran out of memory (scene_parse_main.cc).
constexpr int kOutOfMemoryExit = 3;
// How much of the helper's standard error is kept for a message.
constexpr size_t kStderrKept = 64 << 10;

bool IsExecutableFile(const fs::path& p) {
  struct stat st {};
  return ::stat(p.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(p.c_str(), X_OK) == 0;
}

std::string FormatSeconds(double s) {
  char text[32];
  std::snprintf(text, sizeof(text), "%g", s);
  return text;
}

// The first line of the helper's standard error that says something (a sanitizer report starts
// with a line of '='), without the line break; "" for none.
std::string FirstMessageLine(std::string_view err) {
  while (!err.empty()) {
    const size_t end = std::min(err.find('\n'), err.size());
    const std::string_view line = err.substr(0, end);
    if (std::any_of(line.begin(), line.end(),
                    [](char c) { return std::isalpha(static_cast<unsigned char>(c)); })) {
      return std::string(line.substr(0, 300));
    }
    err.remove_prefix(std::min(end + 1, err.size()));
  }
  return {};
}

// Closes a descriptor on scope exit.
class Fd {
 public:
  explicit Fd(int fd = -1) : fd_(fd) {}
  Fd(const Fd&) = delete;
  Fd& operator=(const Fd&) = delete;
  ~Fd() { Close(); }
  int get() const { return fd_; }
  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }

 private:
  int fd_;
};

Status OsError(std::string_view source_name, std::string_view call, int err) {
  return Status::IOError(source_name, std::string(call) + ": " + std::strerror(err));
}

// A memory file holding `bytes`, at offset 0: the helper's standard input.
Result<int> BytesFile(std::string_view bytes, std::string_view source_name) {
  const int fd = ::memfd_create("mocapdb-scene", MFD_CLOEXEC);
  if (fd < 0) return OsError(source_name, "memfd_create", errno);
  std::string_view left = bytes;
  while (!left.empty()) {
    const ssize_t n = ::write(fd, left.data(), left.size());
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) {
      const int err = errno;
      ::close(fd);
      return OsError(source_name, "writing the scene to a memory file", err);
    }
    left.remove_prefix(static_cast<size_t>(n));
  }
  if (::lseek(fd, 0, SEEK_SET) != 0) {
    const int err = errno;
    ::close(fd);
    return OsError(source_name, "lseek", err);
  }
  return fd;
}

// Starts the helper with `in` as its standard input and `out`, `err` as its standard output
// and error; its pid.
Result<pid_t> SpawnHelper(const fs::path& helper, const std::vector<std::string>& args, int in,
                          int out, int err, std::string_view source_name) {
  posix_spawn_file_actions_t actions;
  posix_spawnattr_t attr;
  if (int e = posix_spawn_file_actions_init(&actions); e != 0) {
    return OsError(source_name, "posix_spawn_file_actions_init", e);
  }
  if (int e = posix_spawnattr_init(&attr); e != 0) {
    posix_spawn_file_actions_destroy(&actions);
    return OsError(source_name, "posix_spawnattr_init", e);
  }
  // dup2 clears close-on-exec on the copies; every other descriptor of ours is close-on-exec
  // or, opened elsewhere without it, inherited harmlessly (the helper touches only 0, 1, 2).
  posix_spawn_file_actions_adddup2(&actions, in, STDIN_FILENO);
  posix_spawn_file_actions_adddup2(&actions, out, STDOUT_FILENO);
  posix_spawn_file_actions_adddup2(&actions, err, STDERR_FILENO);
  // A clean signal state: no blocked signals, every signal at its default (a server that
  // ignores SIGPIPE, a worker thread's mask).
  sigset_t none, all;
  sigemptyset(&none);
  sigfillset(&all);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setsigdefault(&attr, &all);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK | POSIX_SPAWN_SETSIGDEF);
  std::vector<char*> argv;
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int e = ::posix_spawn(&pid, helper.c_str(), &actions, &attr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (e != 0) return OsError(source_name, "starting " + helper.string(), e);
  return pid;
}

// Reads the helper's standard output and error until both end or `deadline` passes; false on
// the deadline.
bool ReadUntilEnd(int out, int err, std::chrono::steady_clock::time_point deadline,
                  std::string* out_bytes, std::string* err_bytes) {
  pollfd fds[2] = {{out, POLLIN, 0}, {err, POLLIN, 0}};
  char buffer[1 << 16];
  while (fds[0].fd >= 0 || fds[1].fd >= 0) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
        deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) return false;
    const int ready = ::poll(fds, 2, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (ready < 0 && errno != EINTR) return true;  // cannot wait: take what came
    if (ready <= 0) continue;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || fds[i].revents == 0) continue;
      const ssize_t n = ::read(fds[i].fd, buffer, sizeof(buffer));
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) {  // end of file: the helper exited or closed it
        fds[i].fd = -1;
        continue;
      }
      std::string* to = i == 0 ? out_bytes : err_bytes;
      if (i == 0 || to->size() < kStderrKept) to->append(buffer, static_cast<size_t>(n));
    }
  }
  return true;
}

// Waits for `pid` until `deadline`; kills it then. false when it had to be killed.
bool WaitUntil(pid_t pid, std::chrono::steady_clock::time_point deadline, int* wstatus) {
  while (true) {
    const pid_t done = ::waitpid(pid, wstatus, WNOHANG);
    if (done == pid || (done < 0 && errno != EINTR)) return true;
    if (std::chrono::steady_clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  ::kill(pid, SIGKILL);
  while (::waitpid(pid, wstatus, 0) < 0 && errno == EINTR) {
  }
  return false;
}

}  // namespace

Result<fs::path> FindSceneParseHelper() {
  std::vector<fs::path> tried;
  if (const char* env = std::getenv(kHelperVariable); env != nullptr && *env != '\0') {
    // An explicit choice is not second-guessed: missing there is missing.
    if (IsExecutableFile(env)) return fs::path(env);
    return Status::NotFound(kHelperName, std::string("the helper program that parses FBX, glTF "
                                                     "and Collada is not at ") +
                                             kHelperVariable + "=" + env);
  }
  std::error_code ec;
  const fs::path self = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) tried.push_back(self.parent_path() / kHelperName);
  // The binary holding this code when it is a shared object (the Python extension module, which
  // the package installs beside the helper): the folder dladdr names for this function.
  Dl_info info{};
  if (::dladdr(reinterpret_cast<const void*>(&FindSceneParseHelper), &info) != 0 &&
      info.dli_fname != nullptr && *info.dli_fname != '\0') {
    const fs::path module = fs::weakly_canonical(info.dli_fname, ec);
    if (!ec && module != self) tried.push_back(module.parent_path() / kHelperName);
  }
#ifdef MOCAPDB_SCENE_PARSE_INSTALLED
  tried.emplace_back(MOCAPDB_SCENE_PARSE_INSTALLED);
#endif
#ifdef MOCAPDB_SCENE_PARSE_BUILT
  tried.emplace_back(MOCAPDB_SCENE_PARSE_BUILT);
#endif
  std::string list;
  for (const fs::path& p : tried) {
    if (IsExecutableFile(p)) return p;
    list += (list.empty() ? "" : ", ") + p.string();
  }
  return Status::NotFound(kHelperName,
                          "the helper program that parses FBX, glTF and Collada is missing "
                          "(looked for " +
                              list + "); install it beside mocapdb or set " + kHelperVariable);
}

Result<std::vector<Motion>> ParseSceneIsolated(std::string_view bytes, std::string_view source_name,
                                               const SceneParseOptions& scene,
                                               const IsolationOptions& options) {
  fs::path helper = options.helper;
  if (helper.empty()) {
    Result<fs::path> found = FindSceneParseHelper();
    if (!found.ok()) {
      return found.status().WithContext(source_name);
    }
    helper = *std::move(found);
  }
  MOCAPDB_ASSIGN_OR_RETURN(const int in_fd, BytesFile(bytes, source_name));
  const Fd in(in_fd);
  int out_pipe[2], err_pipe[2];
  if (::pipe2(out_pipe, O_CLOEXEC) != 0) return OsError(source_name, "pipe", errno);
  Fd out_read(out_pipe[0]), out_write(out_pipe[1]);
  if (::pipe2(err_pipe, O_CLOEXEC) != 0) return OsError(source_name, "pipe", errno);
  Fd err_read(err_pipe[0]), err_write(err_pipe[1]);
  char fps[32];
  std::snprintf(fps, sizeof(fps), "%.17g", scene.frame_rate_hz);
  const std::vector<std::string> args = {helper.filename().string(),
                                         "--source",
                                         std::string(source_name),
                                         "--fps",
                                         fps,
                                         "--external-files",
                                         scene.external_files ? "1" : "0",
                                         "--memory-mb",
                                         std::to_string(options.memory_mb),
                                         "--parent-pid",
                                         std::to_string(::getpid())};
  const auto deadline =
      std::chrono::steady_clock::now() +
      std::chrono::duration_cast<std::chrono::steady_clock::duration>(
          std::chrono::duration<double>(std::clamp(options.time_limit_s, 0.0, 1e9)));
  MOCAPDB_ASSIGN_OR_RETURN(const pid_t pid, SpawnHelper(helper, args, in.get(), out_write.get(),
                                                        err_write.get(), source_name));
  out_write.Close();  // the helper holds the only write ends now: its exit ends the reads
  err_write.Close();
  std::string result, err;
  int wstatus = 0;
  bool in_time = ReadUntilEnd(out_read.get(), err_read.get(), deadline, &result, &err);
  if (in_time) {
    in_time = WaitUntil(pid, deadline, &wstatus);  // kills and reaps it at the deadline
  } else {
    ::kill(pid, SIGKILL);
    while (::waitpid(pid, &wstatus, 0) < 0 && errno == EINTR) {
    }
  }
  if (!in_time) {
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
  const int code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus) : -1;
  if (code == kOutOfMemoryExit) {
    return Status::InvalidArgument(source_name, "the parser ran out of memory (limit " +
                                                    std::to_string(options.memory_mb) + " MB)");
  }
  if (code != 0) {
    const std::string line = FirstMessageLine(err);
    return Status::InvalidArgument(
        source_name, "the parser failed (exit status " + std::to_string(code) +
                         (line.empty() ? "" : ": " + line) + "); nothing of the file was imported");
  }
  return internal::DecodeMotions(result, source_name);
}

}  // namespace mocapdb
