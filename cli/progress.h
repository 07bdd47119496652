// File: cli/progress.h
//
// A progress bar on standard error, drawn only when standard error is a terminal (so logs and
// pipes stay clean) and not more than ~10 times a second. Not thread-safe: call from one thread.
// No Debian package provides one (TOOLCHAIN.md), hence this small class.
#ifndef MOCAPDB_CLI_PROGRESS_H_
#define MOCAPDB_CLI_PROGRESS_H_

#include <chrono>
#include <cstdint>
#include <string>

namespace mocapdb::cli {

class ProgressBar {
 public:
  // `enabled` false draws nothing (--quiet, --json on a terminal still draws on stderr).
  ProgressBar(std::string label, int64_t total, bool enabled);
  ~ProgressBar();
  ProgressBar(const ProgressBar&) = delete;
  ProgressBar& operator=(const ProgressBar&) = delete;

  // Sets the count done so far and the item being worked on.
  void Update(int64_t done, const std::string& item = {});
  // Clears the bar's line.
  void Finish();

 private:
  void Draw(const std::string& item);
  std::string label_;
  int64_t total_;
  int64_t done_ = 0;
  bool enabled_;
  bool drawn_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

// True when standard error is a terminal.
bool StderrIsTerminal();

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_PROGRESS_H_
