// Importing a batch of files: see import_batch.h.
#include "search/import_batch.h"

#include <oneapi/tbb/parallel_pipeline.h>

#include <exception>
#include <optional>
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

// PrepareFileBytes into `out` (whose outcome.path is set).
void PrepareInto(std::string_view bytes, const ImportBatchOptions& options,
                 const CurrentConfig& config, PreparedFile* out) {
  const fs::path& path = out->outcome.path;
  ImportedFile& outcome = out->outcome;
  out->hash = ContentHash(bytes);
  const MotionFormat format = DetectFormat(bytes, path);
  outcome.format = std::string(MotionFormatName(format));
  if (format == MotionFormat::kAsfAmc) {
    Result<fs::path> asf = FindAsfForAmc(path, options.parse);
    if (asf.ok()) outcome.skeleton = asf->string();
  }
  Result<Motion> motion = ParseMotion(bytes, path, options.parse);
  if (!motion.ok()) {
    outcome.status = motion.status();
    return;
  }
  out->motion = std::move(motion).value();
  std::error_code ec;
  const fs::path absolute = fs::weakly_canonical(path, ec);
  out->motion.source = ec ? path.string() : absolute.string();
  outcome.name = out->motion.name;
  outcome.frames = out->motion.frame_count;

  Labels labels;
  if (!options.labels_pattern.empty()) {
    Result<Labels> from_name = LabelsFromPattern(options.labels_pattern, path.stem().string());
    if (!from_name.ok()) {
      outcome.status = from_name.status().WithContext(path.string());
      return;
    }
    labels = std::move(from_name).value();
  }
  if (options.sidecars) {
    Result<std::optional<SidecarLabels>> sidecar = ReadSidecarLabels(path, labels);
    if (!sidecar.ok()) {
      outcome.status = sidecar.status();
      return;
    }
    if (sidecar->has_value()) {
      for (const auto& [key, value] : (*sidecar)->labels) labels[key] = value;
      for (const std::string& w : (*sidecar)->warnings) {
        outcome.warnings.push_back(path.string() + ": " + w);
      }
    }
  }
  for (const auto& [key, value] : options.tags) labels[key] = value;
  for (const auto& [key, value] : out->motion.labels) labels.emplace(key, value);
  out->motion.labels.clear();
  for (const auto& [key, value] : labels) out->motion.labels[CleanName(key)] = CleanName(value);

  Result<PreparedForStorage> prepared =
      PrepareForStorage(out->motion, config.config, config.stored.id);
  if (!prepared.ok()) {
    outcome.status = prepared.status().WithContext(path.string());
    return;
  }
  const std::string left_out = LeftOutWarning(prepared->prepared, out->motion.joint_count());
  if (!left_out.empty()) outcome.warnings.push_back(path.string() + ": " + left_out);
  out->preparation = std::move(prepared->row);
}

}  // namespace

PreparedFile PrepareFileBytes(std::string_view bytes, const fs::path& path,
                              const ImportBatchOptions& options, const CurrentConfig& config) {
  PreparedFile file;
  file.outcome.path = path;
  PrepareInto(bytes, options, config, &file);
  return file;
}

void StorePreparedFile(Archive* archive, PreparedFile* parsed) {
  MOCAPDB_DCHECK(parsed->outcome.status.ok(), "StorePreparedFile: the file did not prepare");
  ImportedFile& outcome = parsed->outcome;
  Result<PutResult> put = archive->Put(parsed->motion, parsed->hash, parsed->preparation);
  if (!put.ok()) {
    outcome.status = put.status().WithContext(outcome.path.string());
    return;
  }
  outcome.kind = put->kind;
  outcome.motion_id = put->id;
  outcome.note = put->note;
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
  std::vector<ImportedFile> outcomes(files.size());
  // slots[i] lives from its parse to its store; at most `window` are filled at once.
  std::vector<std::optional<PreparedFile>> slots(files.size());
  const size_t window = 2 * static_cast<size_t>(options.jobs);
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
                  PreparedFile& file = slots[i].emplace();
                  file.outcome.path = files[i];
                  try {
                    if (options.before_parse) options.before_parse(i);
                    Result<std::string> bytes = ReadFileBytes(files[i]);
                    if (bytes.ok()) {
                      PrepareInto(*bytes, options, config, &file);
                    } else {
                      file.outcome.status = bytes.status();
                    }
                  } catch (...) {
                    file.outcome.status = Unexpected(files[i], std::current_exception());
                  }
                  return i;
                }) &
            oneapi::tbb::make_filter<size_t, void>(
                oneapi::tbb::filter_mode::serial_in_order, [&](size_t i) {
                  PreparedFile& file = *slots[i];
                  if (file.outcome.status.ok()) {
                    try {
                      StorePreparedFile(archive, &file);
                    } catch (...) {
                      file.outcome.status = Unexpected(files[i], std::current_exception());
                    }
                  }
                  outcomes[i] = std::move(file.outcome);
                  slots[i].reset();
                  if (on_file) on_file(i, outcomes[i]);
                }));
  });
  return outcomes;
}

}  // namespace mocapdb::search
