// `mocapdb import DB PATH...`: files are read, hashed, parsed, labelled and prepared for the
// archive's current search configuration (sequences and summary vector) on worker threads, and
// written to the archive by this thread in input order (SQLite has one writer; each file is one
// transaction holding the motion AND its prepared row, so a failing file leaves nothing of itself
// behind and the others go on). Afterwards the coarse index is brought up to date and saved
// (sql::SearchSession::Open adds the new points to the stored index), and so is a stored window
// index of partial queries.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <filesystem>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/output.h"
#include "cli/progress.h"
#include "importers/labels.h"
#include "importers/motion_files.h"
#include "sql/configuration.h"
#include "sql/search_session.h"
#include "storage/archive.h"
#include "storage/content_hash.h"

namespace mocapdb::cli {
namespace {

namespace fs = std::filesystem;

// One file after the worker's part: a motion ready to store, or why not.
struct ParsedFile {
  Status status;
  Motion motion;
  std::string hash;
  StoredPreparation preparation;  // for the archive's current configuration
  std::vector<std::string> warnings;
  std::string format;    // what the content said it is ("bvh", "c3d", ...)
  std::string skeleton;  // AMC: the ASF file used
};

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

ParsedFile ParseOne(const fs::path& path, const ImportOptions& options, const Labels& tags,
                    const sql::CurrentConfig& config) {
  ParsedFile out;
  Result<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) {
    out.status = bytes.status();
    return out;
  }
  out.hash = ContentHash(*bytes);
  const MotionFormat format = DetectFormat(*bytes, path);
  out.format = std::string(MotionFormatName(format));
  if (format == MotionFormat::kAsfAmc) {
    Result<fs::path> asf = FindAsfForAmc(path, options.parse);
    if (asf.ok()) out.skeleton = asf->string();
  }
  Result<Motion> motion = ParseMotion(*bytes, path, options.parse);
  if (!motion.ok()) {
    out.status = motion.status();
    return out;
  }
  out.motion = std::move(motion).value();
  std::error_code ec;
  const fs::path absolute = fs::weakly_canonical(path, ec);
  out.motion.source = ec ? path.string() : absolute.string();

  Labels labels;
  if (!options.labels_pattern.empty()) {
    Result<Labels> from_name = LabelsFromPattern(options.labels_pattern, path.stem().string());
    if (!from_name.ok()) {
      out.status = from_name.status().WithContext(path.string());
      return out;
    }
    labels = std::move(from_name).value();
  }
  if (options.sidecars) {
    Result<std::optional<SidecarLabels>> sidecar = ReadSidecarLabels(path, labels);
    if (!sidecar.ok()) {
      out.status = sidecar.status();
      return out;
    }
    if (sidecar->has_value()) {
      for (const auto& [key, value] : (*sidecar)->labels) labels[key] = value;
      for (const std::string& w : (*sidecar)->warnings) out.warnings.push_back(w);
    }
  }
  for (const auto& [key, value] : tags) labels[key] = value;
  for (const auto& [key, value] : out.motion.labels) labels.emplace(key, value);
  out.motion.labels = std::move(labels);
  Result<sql::PreparedForStorage> prepared =
      sql::PrepareForStorage(out.motion, config.config, config.stored.id);
  if (!prepared.ok()) {
    out.status = prepared.status().WithContext(path.string());
    return out;
  }
  out.preparation = std::move(prepared->row);
  return out;
}

// Parses files on `jobs` threads, handing them to `consume` in input order. At most `window`
// parsed files wait in memory, so a large import does not hold the whole archive at once.
template <typename Consume>
void ParseInOrder(const std::vector<fs::path>& files, const ImportOptions& options,
                  const Labels& tags, const sql::CurrentConfig& config, int jobs, Consume consume) {
  const size_t window = static_cast<size_t>(jobs) * 2;
  std::vector<std::optional<ParsedFile>> slots(files.size());
  std::mutex mu;
  std::condition_variable cv;
  size_t next = 0;      // next file a worker takes
  size_t consumed = 0;  // files handed to `consume`
  auto worker = [&] {
    for (;;) {
      size_t i;
      {
        std::unique_lock lock(mu);
        cv.wait(lock, [&] { return next >= files.size() || next < consumed + window; });
        if (next >= files.size()) return;
        i = next++;
      }
      ParsedFile parsed = ParseOne(files[i], options, tags, config);
      {
        std::lock_guard lock(mu);
        slots[i] = std::move(parsed);
      }
      cv.notify_all();
    }
  };
  std::vector<std::thread> threads;
  for (int t = 0; t < jobs; ++t) threads.emplace_back(worker);
  for (size_t i = 0; i < files.size(); ++i) {
    ParsedFile parsed;
    {
      std::unique_lock lock(mu);
      cv.wait(lock, [&] { return slots[i].has_value(); });
      parsed = std::move(*slots[i]);
      slots[i].reset();
      consumed = i + 1;
    }
    cv.notify_all();
    consume(i, parsed);
  }
  for (std::thread& t : threads) t.join();
}

const char* PutKindName(PutKind kind) {
  switch (kind) {
    case PutKind::kInserted:
      return "inserted";
    case PutKind::kUpdated:
      return "updated";
    case PutKind::kSkipped:
      return "skipped";
  }
  return "?";
}

}  // namespace

int RunImport(const ImportOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  Result<Labels> tags = ParseTags(options.tags);
  if (!tags.ok()) {
    PrintError(std::string(tags.status().message()));
    return ExitCodeFor(tags.status());
  }
  std::vector<fs::path> inputs(options.paths.begin(), options.paths.end());
  Result<FoundFiles> found = FindMotionFiles(inputs);
  if (!found.ok()) {
    PrintError(std::string(found.status().message()));
    return ExitCodeFor(found.status());
  }
  OpenOptions open_options;
  open_options.create_if_missing = true;
  Result<Archive> archive = Archive::Open(options.archive, open_options);
  if (!archive.ok()) {
    PrintError(std::string(archive.status().message()));
    return ExitCodeFor(archive.status());
  }

  Result<sql::CurrentConfig> config = sql::EnsureCurrentConfiguration(&*archive, true);
  if (!config.ok()) {
    PrintError(std::string(config.status().message()));
    return ExitCodeFor(config.status());
  }

  std::vector<std::string> warnings;
  for (const fs::path& orphan : found->orphan_sidecars) {
    warnings.push_back(orphan.string() + ": annotation without a motion file (ignored)");
  }
  int jobs = options.jobs > 0 ? options.jobs
                              : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  jobs = std::max(1, std::min<int>(jobs, static_cast<int>(found->motions.size())));

  int counts[3] = {0, 0, 0};
  std::map<std::string, int> formats;  // what the files' contents said they are
  nlohmann::json files = nlohmann::json::array();
  nlohmann::json failures = nlohmann::json::array();
  ProgressBar progress("import", static_cast<int64_t>(found->motions.size()),
                       !options.output.quiet);
  ParseInOrder(found->motions, options, *tags, *config, jobs, [&](size_t i, ParsedFile& parsed) {
    const std::string path = found->motions[i].string();
    for (const std::string& w : parsed.warnings) warnings.push_back(path + ": " + w);
    if (!parsed.format.empty()) formats[parsed.format]++;
    Status status = parsed.status;
    if (status.ok()) {
      Result<PutResult> put = archive->Put(parsed.motion, parsed.hash, parsed.preparation);
      if (put.ok()) {
        counts[static_cast<int>(put->kind)]++;
        nlohmann::json entry = {{"path", path},
                                {"status", PutKindName(put->kind)},
                                {"motion_id", put->id},
                                {"name", parsed.motion.name},
                                {"frames", parsed.motion.frame_count},
                                {"format", parsed.format}};
        if (!parsed.skeleton.empty()) entry["skeleton"] = parsed.skeleton;
        if (!put->note.empty()) entry["note"] = put->note;
        files.push_back(std::move(entry));
      } else {
        status = put.status().WithContext(path);
      }
    }
    if (!status.ok()) {
      failures.push_back({{"path", path}, {"error", std::string(status.message())}});
      files.push_back({{"path", path}, {"status", "failed"}, {"error", status.message()}});
    }
    progress.Update(static_cast<int64_t>(i + 1), found->motions[i].filename().string());
  });
  progress.Finish();

  // The coarse index: the session adds the new motions' points to the stored index and saves it.
  nlohmann::json index_json;
  Result<sql::SearchSession> session = sql::SearchSession::Open(std::move(archive).value(), {});
  if (!session.ok()) {
    PrintError(std::string(session.status().message()));
    return ExitCodeFor(session.status());
  }
  index_json = {{"points", session->index().size()},
                {"source", sql::IndexSourceName(session->index_source())},
                {"configuration", session->configuration().id}};
  // A stored window index (made by partial queries or reindex) is brought up to date as well,
  // so that the next partial query does not pay for it; none is built here.
  if (session->archive().LoadWindowIndexPart(session->configuration().id, 0).ok()) {
    const Status windows = session->EnsureWindowIndex();
    if (!windows.ok()) {
      PrintError(std::string(windows.message()));
      return ExitCodeFor(windows);
    }
    index_json["windows"] = session->window_index()->windows();
    index_json["window_source"] = sql::IndexSourceName(session->window_index_source());
  }
  if (session->missing() > 0) {
    warnings.push_back(std::to_string(session->missing()) +
                       " motions lack the current configuration's sequences: run `mocapdb "
                       "reindex " +
                       options.archive + "`");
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
    nlohmann::json summary = {{"archive", options.archive}, {"files", found->motions.size()},
                              {"inserted", counts[0]},      {"updated", counts[1]},
                              {"skipped", counts[2]},       {"failed", failed},
                              {"seconds", seconds},         {"jobs", jobs},
                              {"failures", failures},       {"warnings", warnings},
                              {"index", index_json},        {"results", files},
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
  if (!write_status.ok()) {
    PrintError(std::string(write_status.message()));
    return ExitCodeFor(write_status);
  }
  return failed > 0 ? kExitSomeFailed : kExitOk;
}

void PrintError(const std::string& message) {
  std::fprintf(stderr, "mocapdb: %s\n", message.c_str());
}

}  // namespace mocapdb::cli
