// `mocapdb reindex DB`: prepares every motion lacking the current configuration's sequences
// (parallel preparation on all cores or -j threads, 64 motions per write transaction, a progress
// bar on a terminal), rebuilds and saves the coarse index, and reports counts and time.
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "cli/progress.h"
#include "search/search_session.h"

namespace mocapdb::cli {
int RunReindex(const ReindexOptions& options) {
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/true);
  if (!archive.ok()) return Fail(archive.status());
  Result<search::SearchSession> session =
      search::SearchSession::Open(std::move(archive).value(), {});
  if (!session.ok()) return Fail(session.status());
  ProgressBar progress("reindex", session->missing(), !options.output.quiet);
  search::ReindexOptions reindex;
  reindex.threads = options.jobs;
  reindex.progress = [&](int64_t done, int64_t) { progress.Update(done); };
  Result<search::ReindexReport> report = session->Reindex(reindex);
  progress.Finish();
  if (!report.ok()) return Fail(report.status());
  if (!options.output.quiet) {
    for (const std::string& f : report->failures) PrintError(f);
  }
  Status written;
  if (options.output.json) {
    nlohmann::json out = {{"archive", ArchiveDisplayName(options.archive)},
                          {"configuration",
                           {{"id", session->stored_configuration().id},
                            {"key", session->stored_configuration().key}}},
                          {"motions", report->motions},
                          {"up_to_date", report->up_to_date},
                          {"prepared", report->prepared},
                          {"failed", report->failures.size()},
                          {"failures", report->failures},
                          {"index_points", report->index_points},
                          {"window_points", report->window_points},
                          {"seconds", report->seconds}};
    written = WriteJson(out, options.output.out);
  } else {
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%lld motions: %lld prepared, %lld up to date, %zu failed; index of %lld "
                  "points, window index of %lld windows; %.2f s\n",
                  static_cast<long long>(report->motions), static_cast<long long>(report->prepared),
                  static_cast<long long>(report->up_to_date), report->failures.size(),
                  static_cast<long long>(report->index_points),
                  static_cast<long long>(report->window_points), report->seconds);
    written = WriteOutput(line, options.output.out);
  }
  if (!written.ok()) return Fail(written);
  return report->failures.empty() ? kExitOk : kExitSomeFailed;
}

}  // namespace mocapdb::cli
