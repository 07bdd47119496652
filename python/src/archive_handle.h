// File: python/src/archive_handle.h
//
// The C++ object behind mocapdb.Archive: one archive (storage/archive.h) and, once a query needs
// it, the search session that owns it (search/search_session.h). A session reads the stored
// summaries and indexes when it opens, so every write through the handle (import, remove,
// set_label, config, reindex) drops it (Changed) and the next query opens a fresh one; reads
// reuse it, so repeated queries keep its caches.
//
// Thread safety: a Python Archive may be used from several Python threads; every method takes
// mutex() (without the GIL) for its whole C++ part, so calls are serialised. A call interrupted
// by Ctrl-C (interruptible.h) keeps the handle alive and the mutex held until its worker ends.
#ifndef MOCAPDB_PYTHON_SRC_ARCHIVE_HANDLE_H_
#define MOCAPDB_PYTHON_SRC_ARCHIVE_HANDLE_H_

#include <pybind11/pybind11.h>

#include <memory>
#include <mutex>
#include <optional>
#include <string>

#include "search/search_session.h"
#include "storage/archive.h"

namespace mocapdb::python {

class ArchiveHandle {
 public:
  // Archive::Open(path, {create_if_missing = create, read_only}); the path is passed as given
  // (a file, or any URI Archive::Open accepts). Its errors; InvalidInput when both create and
  // read_only are set.
  static std::shared_ptr<ArchiveHandle> Open(const std::string& path, bool create, bool read_only);

  std::mutex& mutex() { return mutex_; }
  // The following REQUIRE mutex() held.
  // The archive (the session's when one is open).
  Archive& archive();
  // The search session, opened on first need (writable unless read_only: a refreshed coarse
  // index is saved, as `mocapdb query` does). SearchSession::Open's errors.
  search::SearchSession& session();
  // After a write: the session is dropped, the next session() opens a new one.
  void Changed();
  // NotSupported "<path>: archive opened read-only" (Archive's own words) when read-only.
  void CheckWritable() const;

  const std::string& path() const { return path_; }
  bool read_only() const { return options_.read_only; }

 private:
  ArchiveHandle(std::string path, OpenOptions options, Archive archive);

  std::mutex mutex_;
  std::string path_;
  OpenOptions options_;
  std::optional<Archive> archive_;
  std::optional<search::SearchSession> session_;
};

using ArchiveClass = pybind11::class_<ArchiveHandle, std::shared_ptr<ArchiveHandle>>;

// Each binding file adds its methods to mocapdb._Archive.
void AddImportMethods(ArchiveClass& c);
void AddQueryMethods(ArchiveClass& c);
void AddSqlMethods(ArchiveClass& c);
void AddEvalMethods(ArchiveClass& c);

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_ARCHIVE_HANDLE_H_
