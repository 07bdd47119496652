// Archive.import_files: search::ImportFiles as `mocapdb import` runs it (files and folders
// found by FindMotionFiles, labels from a name pattern, sidecars and tags, parsing on `jobs`
// threads, each file one transaction), then the coarse index brought up to date by opening the
// session. Returns the summary of `mocapdb import --json`: files, inserted, updated, skipped,
// failed, formats, warnings, failures, seconds, jobs, results (one dict per file: path, status
// "inserted" / "updated" / "skipped" / "failed", and motion_id, name, frames, format, note, or
// error). A failing file is reported, not raised: the others go on, as in the CLI.
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <optional>
#include <set>
#include <thread>

#include "importers/motion_files.h"
#include "python/src/archive_handle.h"
#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "search/import_batch.h"
#include "storage/put_kind_name.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

struct ImportReport {
  size_t files = 0;
  int jobs = 1;
  std::vector<search::ImportedFile> outcomes;
  std::vector<std::string> warnings;
  double seconds = 0;
};

ImportReport Import(ArchiveHandle& h, const std::vector<std::filesystem::path>& inputs,
                    search::ImportBatchOptions batch, int jobs) {
  const auto start = std::chrono::steady_clock::now();
  h.CheckWritable();
  FoundFiles found = ValueOrThrow(FindMotionFiles(inputs));
  ImportReport r;
  for (const auto& orphan : found.orphan_sidecars) {
    r.warnings.push_back(orphan.string() + ": annotation without a motion file (ignored)");
  }
  Archive& archive = h.archive();
  const search::CurrentConfig config =
      ValueOrThrow(search::EnsureCurrentConfiguration(&archive, true));
  if (jobs <= 0) jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  batch.jobs = std::max(1, std::min<int>(jobs, static_cast<int>(found.motions.size())));
  r.jobs = batch.jobs;
  r.files = found.motions.size();
  r.outcomes = search::ImportFiles(&archive, config, found.motions, batch, {});
  h.Changed();
  // As `mocapdb import`: the session adds the new points to the stored index and saves it.
  search::SearchSession& session = h.session();
  if (session.missing() > 0) {
    r.warnings.push_back(std::to_string(session.missing()) +
                         " motions lack the current configuration's sequences: run reindex()");
  }
  for (const auto& file : r.outcomes) {
    for (const std::string& w : file.warnings) r.warnings.push_back(w);
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

py::dict ReportDict(const ImportReport& r) {
  int counts[3] = {0, 0, 0};
  std::map<std::string, int> formats;
  std::set<size_t> counted;  // files whose format is counted
  py::list results;
  py::list failures;
  for (const search::ImportedFile& file : r.outcomes) {
    // Once per file: a file of several animations gives several outcomes.
    if (!file.format.empty() && counted.insert(file.file).second) formats[file.format]++;
    py::dict entry;
    entry["path"] = file.path.string();
    if (file.status.ok()) {
      counts[static_cast<int>(file.kind)]++;
      entry["status"] = PutKindName(file.kind);
      entry["motion_id"] = file.motion_id;
      entry["name"] = file.name;
      entry["frames"] = file.frames;
      entry["format"] = file.format;
      if (!file.skeleton.empty()) entry["skeleton"] = file.skeleton;
      if (!file.note.empty()) entry["note"] = file.note;
    } else {
      entry["status"] = "failed";
      entry["error"] = std::string(file.status.message());
      py::dict failure;
      failure["path"] = file.path.string();
      failure["error"] = std::string(file.status.message());
      failures.append(failure);
    }
    results.append(entry);
  }
  py::dict out;
  out["files"] = r.files;
  out["inserted"] = counts[0];
  out["updated"] = counts[1];
  out["skipped"] = counts[2];
  out["failed"] = py::len(failures);
  out["formats"] = formats;
  out["warnings"] = r.warnings;
  out["failures"] = failures;
  out["seconds"] = r.seconds;
  out["jobs"] = r.jobs;
  out["results"] = results;
  return out;
}

}  // namespace

void AddImportMethods(ArchiveClass& c) {
  c.def(
      "import_files",
      [](const std::shared_ptr<ArchiveHandle>& h, const std::vector<std::filesystem::path>& paths,
         const std::string& labels, const Labels& tags, bool sidecars, int jobs,
         std::optional<double> fps, std::optional<std::filesystem::path> asf) {
        search::ImportBatchOptions batch;
        batch.labels_pattern = labels;
        batch.tags = tags;
        batch.sidecars = sidecars;
        if (fps) batch.parse.amc_fps = *fps;
        if (asf) batch.parse.asf = *asf;
        ImportReport r = RunInterruptible([h, paths, batch, jobs] {
          std::lock_guard<std::mutex> lock(h->mutex());
          return Import(*h, paths, batch, jobs);
        });
        return ReportDict(r);
      },
      py::arg("paths"), py::arg("labels") = "", py::arg("tags") = Labels{},
      py::arg("sidecars") = true, py::arg("jobs") = 0, py::arg("fps") = py::none(),
      py::arg("asf") = py::none());
}

}  // namespace mocapdb::python
