// Importing a batch of files: see import_batch.h.
#include "search/import_batch.h"

#include <oneapi/tbb/parallel_pipeline.h>

#include <chrono>
#include <exception>
#include <optional>
#include <set>
#include <utility>

#include "engine/parallel.h"
#include "importers/clean_name.h"
#include "importers/labels.h"
#include "storage/content_hash.h"

namespace mocapdb::search {
namespace {

namespace fs = std::filesystem;

constexpr size_t kLeftOutNamesShown = 8;

Status Unexpected(const fs::path& path, std::exception_ptr error) {
  std::string what = "unknown exception";
  try {
    std::rethrow_exception(std::move(error));
  } catch (const std::exception& e) {
    what = e.what();
  } catch (...) {
  }
  return Status::Internal(path.string(), "unexpected error: " + CleanName(what));
}

// The labels of the file at `path` (pattern, sidecar, tags; sidecar warnings into `warnings`).
Result<Labels> FileLabels(const fs::path& path, const ImportBatchOptions& options,
                          std::vector<std::string>* warnings) {
  Labels labels;
  if (!options.labels_pattern.empty()) {
    Result<Labels> from_name = LabelsFromPattern(options.labels_pattern, path.stem().string());
    if (!from_name.ok()) return from_name.status().WithContext(path.string());
    labels = std::move(from_name).value();
  }
  if (options.sidecars) {
    MOCAPDB_ASSIGN_OR_RETURN(std::optional<SidecarLabels> sidecar, ReadSidecarLabels(path, labels));
    if (sidecar.has_value()) {
      for (const auto& [key, value] : sidecar->labels) labels[key] = value;
      for (const std::string& w : sidecar->warnings) warnings->push_back(path.string() + ": " + w);
    }
  }
  for (const auto& [key, value] : options.tags) labels[key] = value;
  return labels;
}

// PrepareFileMotions into `out` (which holds one element whose outcome.path and file are set).
void PrepareInto(std::string_view bytes, const ImportBatchOptions& options,
                 const CurrentConfig& config, std::vector<PreparedFile>* out) {
  PreparedFile& head = out->front();
  const fs::path path = head.outcome.path;
  ImportedFile& outcome = head.outcome;
  const std::string file_hash = ContentHash(bytes);
  const MotionFormat format = DetectFormat(bytes, path);
  outcome.format = std::string(MotionFormatName(format));
  if (format == MotionFormat::kAsfAmc) {
    Result<fs::path> asf = FindAsfForAmc(path, options.parse);
    if (asf.ok()) outcome.skeleton = asf->string();
  }
  // Every animation, or the one options.parse.animation names (`import --animation`).
  Result<std::vector<Motion>> motions = options.parse.animation.empty()
                                            ? ParseMotions(bytes, path, options.parse)
                                            : Result<std::vector<Motion>>(Status::Ok());
  if (!options.parse.animation.empty()) {
    Result<Motion> one = ParseMotion(bytes, path, options.parse);
    if (one.ok()) {
      motions = std::vector<Motion>{};
      motions->push_back(std::move(one).value());
    } else {
      motions = one.status();
    }
  }
  if (!motions.ok()) {
    outcome.status = motions.status();
    return;
  }
  std::vector<std::string> warnings;
  Result<Labels> file_labels = FileLabels(path, options, &warnings);
  if (!file_labels.ok()) {
    outcome.status = file_labels.status();
    return;
  }
  std::error_code ec;
  const fs::path absolute = fs::weakly_canonical(path, ec);
  const std::string source = ec ? path.string() : absolute.string();
  const std::string stem = path.stem().string();
  const ImportedFile file_outcome = outcome;  // path, file, format, skeleton
  std::vector<PreparedFile> prepared_motions;
  std::set<std::string> keys;  // the animations' names, made unique for sources and hashes
  for (size_t k = 0; k < motions->size(); ++k) {
    PreparedFile& item = prepared_motions.emplace_back();
    item.outcome = file_outcome;
    item.motion = std::move((*motions)[k]);
    std::string place = path.string();
    // An animation of a file holding several is named "<stem>#<animation>" (ParseMotions, and
    // ParseMotion's choice with --animation): the same source and hash whether all are imported
    // or one.
    const std::string& name = item.motion.name;
    if (name.size() > stem.size() + 1 && name.compare(0, stem.size() + 1, stem + "#") == 0) {
      item.outcome.animation = name.substr(stem.size() + 1);
      std::string key = item.outcome.animation;
      if (!keys.insert(key).second) key += "#" + std::to_string(k);
      keys.insert(key);
      place += "#" + key;
      item.motion.source = source + "#" + key;
      item.hash = ContentHash(file_hash + "#" + key);
    } else {
      item.motion.source = source;
      item.hash = file_hash;
    }
    item.outcome.name = item.motion.name;
    item.outcome.frames = item.motion.frame_count;
    if (k == 0) item.outcome.warnings = warnings;

    Labels labels = *file_labels;
    for (const auto& [key, value] : item.motion.labels) labels.emplace(key, value);
    item.motion.labels.clear();
    for (const auto& [key, value] : labels) item.motion.labels[CleanName(key)] = CleanName(value);

    Result<PreparedForStorage> prepared =
        PrepareForStorage(item.motion, config.config, config.stored.id);
    if (!prepared.ok()) {
      outcome.status = prepared.status().WithContext(place);
      outcome.name = item.outcome.name;
      outcome.frames = item.outcome.frames;
      return;  // nothing of the file is stored
    }
    const std::string left_out = LeftOutWarning(prepared->prepared, item.motion.joint_count());
    if (!left_out.empty()) item.outcome.warnings.push_back(place + ": " + left_out);
    item.preparation = std::move(prepared->row);
  }
  *out = std::move(prepared_motions);
}

// Collapses the motions of a file to one failed outcome: motion k failed with `failed` (a
// message that does not name the file). A file of one motion says "<path>: <fault>", one of
// several "<path>#<animation>: <fault>".
void FailFile(std::vector<PreparedFile>* motions, size_t k, const Status& failed) {
  ImportedFile outcome = std::move(motions->front().outcome);
  const std::string place = motions->size() == 1
                                ? outcome.path.string()
                                : outcome.path.string() + "#" + (*motions)[k].outcome.animation;
  outcome.status = Status(failed.code(), place, failed.message());
  outcome.animation.clear();
  outcome.motion_id = 0;
  motions->clear();
  motions->emplace_back().outcome = std::move(outcome);
}

// The files the store stage has taken and not yet stored: they go to the archive together, in
// one Archive::PutGroups call (one transaction on SQLite), then are reported in input order.
class StoreBatch {
 public:
  // A batch is stored once it holds this many files or bytes of frames and sequences, or when a
  // file arrives kWait after its first: one commit for many files, without holding much in
  // memory or keeping a slow import's stored files unreported for long.
  static constexpr size_t kFiles = 32;
  static constexpr size_t kBytes = size_t{32} << 20;
  static constexpr std::chrono::milliseconds kWait{1000};

  StoreBatch(Archive* archive, std::vector<std::vector<ImportedFile>>* outcomes,
             const std::function<void(size_t, const ImportedFile&)>& on_file)
      : archive_(archive), outcomes_(outcomes), on_file_(on_file) {}

  // Takes file i's motions (failed or not); stores the batch when it is full.
  void Add(size_t i, std::vector<PreparedFile> motions) {
    if (files_.empty()) first_ = std::chrono::steady_clock::now();
    for (const PreparedFile& m : motions) {
      bytes_ += sizeof(float) *
                    (static_cast<size_t>(m.motion.positions.size()) + m.motion.channels.size()) +
                m.preparation.sequences.size();
    }
    files_.emplace_back(i, std::move(motions));
    if (files_.size() >= kFiles || bytes_ >= kBytes ||
        std::chrono::steady_clock::now() - first_ >= kWait) {
      Flush();
    }
  }

  // Stores the files taken so far and reports them.
  void Flush() {
    std::vector<size_t> stored;  // files_ indexes of the files to store
    for (size_t f = 0; f < files_.size(); ++f) {
      if (files_[f].second.front().outcome.status.ok()) stored.push_back(f);
    }
    std::vector<PutGroupResult> results = Store(stored);
    if (results.size() != stored.size()) {
      // The transaction failed as a whole: store each file alone, so that only a file that
      // cannot be stored fails, with its own error.
      results.clear();
      for (size_t f : stored) {
        std::vector<PutGroupResult> one = Store({f});
        results.push_back(std::move(one.front()));
      }
    }
    for (size_t r = 0; r < stored.size(); ++r) {
      std::vector<PreparedFile>& motions = files_[stored[r]].second;
      PutGroupResult& result = results[r];
      if (!result.status.ok()) {
        FailFile(&motions, result.failed_motion, result.status);
        continue;
      }
      for (size_t k = 0; k < motions.size(); ++k) {
        ImportedFile& outcome = motions[k].outcome;
        outcome.kind = result.puts[k].kind;
        outcome.motion_id = result.puts[k].id;
        outcome.note = std::move(result.puts[k].note);
      }
    }
    for (auto& [i, motions] : files_) {
      for (PreparedFile& motion : motions) {
        (*outcomes_)[i].push_back(std::move(motion.outcome));
        if (on_file_) on_file_(i, (*outcomes_)[i].back());
      }
    }
    files_.clear();
    bytes_ = 0;
  }

 private:
  // Archive::PutGroups of the files at `indexes` of files_: a result per file, or one failed
  // result per file when the call failed as a whole (an exception of a defect included).
  std::vector<PutGroupResult> Store(const std::vector<size_t>& indexes) {
    std::vector<std::vector<PutRequest>> groups;
    for (size_t f : indexes) {
      std::vector<PutRequest>& group = groups.emplace_back();
      for (const PreparedFile& m : files_[f].second) {
        group.push_back(PutRequest{&m.motion, m.hash, &m.preparation});
      }
    }
    if (groups.empty()) return {};
    Status failed;
    try {
      Result<std::vector<PutGroupResult>> put = archive_->PutGroups(groups);
      if (put.ok()) return std::move(put).value();
      failed = std::move(put).status();
    } catch (...) {
      failed = Unexpected("", std::current_exception());
    }
    if (indexes.size() > 1) return {};  // the caller retries file by file
    std::vector<PutGroupResult> one(1);
    one.front().status = std::move(failed);
    return one;
  }

  Archive* archive_;
  std::vector<std::vector<ImportedFile>>* outcomes_;
  const std::function<void(size_t, const ImportedFile&)>& on_file_;
  std::vector<std::pair<size_t, std::vector<PreparedFile>>> files_;
  size_t bytes_ = 0;
  std::chrono::steady_clock::time_point first_;
};

}  // namespace

std::vector<PreparedFile> PrepareFileMotions(std::string_view bytes, const fs::path& path,
                                             const ImportBatchOptions& options,
                                             const CurrentConfig& config) {
  std::vector<PreparedFile> motions(1);
  motions.front().outcome.path = path;
  PrepareInto(bytes, options, config, &motions);
  return motions;
}

PreparedFile PrepareFileBytes(std::string_view bytes, const fs::path& path,
                              const ImportBatchOptions& options, const CurrentConfig& config) {
  return std::move(PrepareFileMotions(bytes, path, options, config).front());
}

std::string LeftOutWarning(const engine::Prepared& prepared, int joint_count) {
  if (prepared.left_out.empty()) return "";
  std::string names;
  for (size_t i = 0; i < prepared.left_out.size() && i < kLeftOutNamesShown; ++i) {
    names += (i == 0 ? "" : ", ") + prepared.left_out[i];
  }
  if (prepared.left_out.size() > kLeftOutNamesShown) names += ", ...";
  return "left out " + std::to_string(prepared.left_out.size()) + " of " +
         std::to_string(joint_count) + " joints with no valid frame: " + names;
}

std::vector<ImportedFile> ImportFiles(
    Archive* archive, const CurrentConfig& config, const std::vector<fs::path>& files,
    const ImportBatchOptions& options,
    const std::function<void(size_t, const ImportedFile&)>& on_file) {
  MOCAPDB_DCHECK(options.jobs >= 1, "ImportFiles: jobs must be at least 1");
  std::vector<std::vector<ImportedFile>> outcomes(files.size());
  // slots[i] lives from its parse to its store; at most `window` are filled at once.
  std::vector<std::vector<PreparedFile>> slots(files.size());
  // Parsing goes on while a batch is stored: room for a batch beyond the workers' files.
  const size_t window = 2 * static_cast<size_t>(options.jobs) + 2 * StoreBatch::kFiles;
  StoreBatch batch(archive, &outcomes, on_file);
  size_t next = 0;
  engine::RunInArena(options.jobs, [&] {
    oneapi::tbb::parallel_pipeline(
        window,
        oneapi::tbb::make_filter<void, size_t>(oneapi::tbb::filter_mode::serial_in_order,
                                               [&](oneapi::tbb::flow_control& control) -> size_t {
                                                 if (next >= files.size()) {
                                                   control.stop();
                                                   return 0;
                                                 }
                                                 return next++;
                                               }) &
            oneapi::tbb::make_filter<size_t, size_t>(
                oneapi::tbb::filter_mode::parallel,
                [&](size_t i) {
                  std::vector<PreparedFile>& motions = slots[i];
                  motions.resize(1);
                  motions.front().outcome.path = files[i];
                  motions.front().outcome.file = i;
                  try {
                    if (options.before_parse) options.before_parse(i);
                    Result<std::string> bytes = ReadFileBytes(files[i]);
                    if (bytes.ok()) {
                      PrepareInto(*bytes, options, config, &motions);
                    } else {
                      motions.front().outcome.status = bytes.status();
                    }
                  } catch (...) {
                    motions.resize(1);
                    motions.front().outcome.status = Unexpected(files[i], std::current_exception());
                  }
                  return i;
                }) &
            oneapi::tbb::make_filter<size_t, void>(
                oneapi::tbb::filter_mode::serial_in_order, [&](size_t i) {
                  std::vector<PreparedFile> motions = std::move(slots[i]);
                  for (size_t k = 0;
                       k < motions.size() && motions[k].outcome.status.ok() && options.before_store;
                       ++k) {
                    try {
                      options.before_store(i, k);
                    } catch (...) {
                      FailFile(&motions, k, Unexpected("", std::current_exception()));
                    }
                  }
                  batch.Add(i, std::move(motions));
                }));
  });
  batch.Flush();
  std::vector<ImportedFile> all;
  all.reserve(files.size());
  for (std::vector<ImportedFile>& file : outcomes) {
    for (ImportedFile& outcome : file) all.push_back(std::move(outcome));
  }
  return all;
}

}  // namespace mocapdb::search
