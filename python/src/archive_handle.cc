// The archive and its search session behind mocapdb.Archive: see archive_handle.h.
#include "python/src/archive_handle.h"

#include "python/src/errors.h"

namespace mocapdb::python {

std::shared_ptr<ArchiveHandle> ArchiveHandle::Open(const std::string& path, bool create,
                                                   bool read_only) {
  if (create && read_only) {
    ThrowInvalid("open(" + path + ")", "create=True and read_only=True exclude each other");
  }
  OpenOptions options;
  options.create_if_missing = create;
  options.read_only = read_only;
  Archive archive = ValueOrThrow(Archive::Open(path, options));
  return std::shared_ptr<ArchiveHandle>(new ArchiveHandle(path, options, std::move(archive)));
}

ArchiveHandle::ArchiveHandle(std::string path, OpenOptions options, Archive archive)
    : path_(std::move(path)), options_(options), archive_(std::move(archive)) {
  options_.create_if_missing = false;  // created once; a reopen must find it
}

Archive& ArchiveHandle::archive() {
  if (session_) return session_->archive();
  if (!archive_) archive_.emplace(ValueOrThrow(Archive::Open(path_, options_)));
  return *archive_;
}

search::SearchSession& ArchiveHandle::session() {
  if (session_) return *session_;
  Archive archive_for_session = std::move(archive());
  archive_.reset();
  search::SessionOptions options;
  options.writable = !options_.read_only;
  Result<search::SearchSession> opened =
      search::SearchSession::Open(std::move(archive_for_session), options);
  if (!opened.ok()) throw StatusError(opened.status());  // archive() reopens on the next call
  session_.emplace(std::move(opened).value());
  return *session_;
}

void ArchiveHandle::Changed() { session_.reset(); }

void ArchiveHandle::CheckWritable() const {
  if (options_.read_only)
    throw StatusError(Status::NotSupported(path_, "archive opened read-only"));
}

}  // namespace mocapdb::python
