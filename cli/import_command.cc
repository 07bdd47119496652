// `mocapdb import DB PATH...`: the files go through search::ImportFiles (parsed and prepared on
// worker threads, stored in input order, each file one transaction: a failing file leaves nothing
// of itself behind and the others go on), with a progress bar and the summary. Afterwards the
// coarse index is brought up to date and saved (search::SearchSession::Open adds the new points to
// the stored index), and so is a stored window index of partial queries.
#include <algorithm>
#include <chrono>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <thread>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/output.h"
#include "cli/progress.h"
#include "importers/motion_files.h"
#include "search/configuration.h"
#include "search/import_batch.h"
#include "search/search_session.h"
#include "storage/archive.h"
#include "storage/put_kind_name.h"
#include "storage/shard_set.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;

Result<Labels> ParseTags(const std::vector<std::string>& tags) {
  Labels out;
  for (const std::string& tag : tags) {
    const size_t eq = tag.find('=');
    if (eq == std::string::npos || eq == 0) {
      return Status::InvalidArgument("--tag " + tag, "expected key=value");
    }
    out[tag.substr(0, eq)] = tag.substr(eq + 1);
  }
  return out;
}

}  // namespace

int RunImport(const ImportOptions& options) {
  if (storage::IsShardSetLocation(options.archive)) return RunShardedImport(options);
  const auto start = std::chrono::steady_clock::now();
  Result<Labels> tags = ParseTags(options.tags);
  if (!tags.ok()) return Fail(tags.status());
  std::vector<fs::path> inputs(options.paths.begin(), options.paths.end());
  Result<FoundFiles> found = FindMotionFiles(inputs);
  if (!found.ok()) return Fail(found.status());
  OpenOptions open_options;
  open_options.create_if_missing = true;
  Result<Archive> archive = Archive::Open(options.archive, open_options);
  if (!archive.ok()) return Fail(archive.status());
  // A handle that may not write (a reader role, a standby) fails here, once, not file by file.
  if (Status writable = archive->CheckWritable(); !writable.ok()) return Fail(writable);

  Result<search::CurrentConfig> config = search::EnsureCurrentConfiguration(&*archive, true);
  if (!config.ok()) return Fail(config.status());

  std::vector<std::string> warnings;
  for (const fs::path& orphan : found->orphan_sidecars) {
    warnings.push_back(orphan.string() + ": annotation without a motion file (ignored)");
  }
  int jobs = options.jobs > 0 ? options.jobs
                              : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(found->motions.size())));

  int counts[3] = {0, 0, 0};
  std::map<std::string, int> formats;  // what the files' contents said they are
  std::set<size_t> counted;            // files whose format is counted
  nlohmann::json files = nlohmann::json::array();
  nlohmann::json failures = nlohmann::json::array();
  ProgressBar progress("import", static_cast<int64_t>(found->motions.size()),
                       !options.output.quiet);
  search::ImportBatchOptions batch;
  batch.parse = options.parse;
  batch.labels_pattern = options.labels_pattern;
  batch.sidecars = options.sidecars;
  batch.tags = *tags;
  batch.jobs = jobs;
  search::ImportFiles(&*archive, *config, found->motions, batch,
                      [&](size_t i, const search::ImportedFile& file) {
                        const std::string path = file.path.string();
                        for (const std::string& w : file.warnings) warnings.push_back(w);
                        // Once per file: a file of several animations gives several outcomes.
                        if (!file.format.empty() && counted.insert(i).second) {
                          formats[file.format]++;
                        }
                        if (file.status.ok()) {
                          counts[static_cast<int>(file.kind)]++;
                          nlohmann::json entry = {{"path", path},
                                                  {"status", PutKindName(file.kind)},
                                                  {"motion_id", file.motion_id},
                                                  {"name", file.name},
                                                  {"frames", file.frames},
                                                  {"format", file.format}};
                          if (!file.skeleton.empty()) entry["skeleton"] = file.skeleton;
                          if (!file.note.empty()) entry["note"] = file.note;
                          files.push_back(std::move(entry));
                        } else {
                          const std::string error(file.status.message());
                          failures.push_back({{"path", path}, {"error", error}});
                          files.push_back({{"path", path}, {"status", "failed"}, {"error", error}});
                        }
                        progress.Update(static_cast<int64_t>(i + 1), file.path.filename().string());
                      });
  progress.Finish();

  // The coarse index: the session adds the new motions' points to the stored index and saves it.
  nlohmann::json index_json;
  Result<search::SearchSession> session =
      search::SearchSession::Open(std::move(archive).value(), {});
  if (!session.ok()) return Fail(session.status());
  index_json = {{"points", session->index().size()},
                {"source", search::IndexSourceName(session->index_source())},
                {"configuration", session->stored_configuration().id}};
  // A stored window index (made by partial queries or reindex) is brought up to date as well,
  // so that the next partial query does not pay for it; none is built here.
  if (session->archive().LoadWindowIndexPart(session->stored_configuration().id, 0).ok()) {
    const Status windows = session->EnsureWindowIndex();
    if (!windows.ok()) return Fail(windows);
    index_json["windows"] = session->window_index()->windows();
    index_json["window_source"] = search::IndexSourceName(session->window_index_source());
  }
  if (session->missing() > 0) {
    warnings.push_back(std::to_string(session->missing()) +
                       " motions lack the current configuration's sequences: run `mocapdb "
                       "reindex " +
                       ArchiveDisplayName(options.archive) + "`");
  }

  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const int failed = static_cast<int>(failures.size());
  if (!options.output.quiet) {
    for (const std::string& w : warnings) std::fprintf(stderr, "mocapdb: warning: %s\n", w.c_str());
    for (const auto& f : failures) {
      PrintError(f["error"].get<std::string>());
    }
  }
  Status write_status;
  if (options.output.json) {
    nlohmann::json summary = {{"archive", ArchiveDisplayName(options.archive)},
                              {"files", found->motions.size()},
                              {"inserted", counts[0]},
                              {"updated", counts[1]},
                              {"skipped", counts[2]},
                              {"failed", failed},
                              {"seconds", seconds},
                              {"jobs", jobs},
                              {"failures", failures},
                              {"warnings", warnings},
                              {"index", index_json},
                              {"results", files},
                              {"formats", formats}};
    write_status = WriteJson(summary, options.output.out);
  } else {
    // "3 files (2 bvh, 1 c3d): ..." -- what the contents were, not the extensions.
    std::string kinds;
    for (const auto& [name, n] : formats) {
      kinds += (kinds.empty() ? "" : ", ") + std::to_string(n) + " " + name;
    }
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%zu files%s: %d inserted, %d updated, %d skipped, %d failed in %.2f s\n",
                  found->motions.size(), kinds.empty() ? "" : (" (" + kinds + ")").c_str(),
                  counts[0], counts[1], counts[2], failed, seconds);
    write_status = WriteOutput(line, options.output.out);
  }
  if (!write_status.ok()) return Fail(write_status);
  return failed > 0 ? kExitSomeFailed : kExitOk;
}

}  // namespace mocapdb::cli
