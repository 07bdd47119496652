// Archive: the backend-neutral handle of archive.h. Open tells a PostgreSQL location from a
// path and opens the backend; every other method forwards to it (internal/backend.h).
#include "storage/archive.h"

#include <libpq-fe.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <utility>

#include "storage/backend.h"
#include "storage/internal/postgres_backend.h"
#include "storage/internal/sqlite_backend.h"

namespace mocapdb {

bool IsPostgresLocation(std::string_view location) {
  if (location.starts_with("postgresql://") || location.starts_with("postgres://")) return true;
  // libpq's keyword/value form: "service=team", "host=db port=5433 dbname=mocap". A path that
  // happens to hold '=' ("take=2.mocapdb") names no libpq keyword, so libpq's parser refuses it.
  if (location.find('=') == std::string_view::npos) return false;
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(std::string(location).c_str(), &error);
  PQfreemem(error);
  if (options == nullptr) return false;
  PQconninfoFree(options);
  return true;
}

std::string ArchiveDisplayName(std::string_view location) {
  if (!IsPostgresLocation(location)) return std::string(location);
  char* error = nullptr;
  PQconninfoOption* options = PQconninfoParse(std::string(location).c_str(), &error);
  PQfreemem(error);
  if (options == nullptr) return "postgresql://";
  std::string user, host, port, db;
  for (PQconninfoOption* o = options; o->keyword != nullptr; ++o) {
    if (o->val == nullptr) continue;
    const std::string_view key = o->keyword;
    if (key == "user") user = o->val;
    if (key == "host") host = o->val;
    if (key == "port") port = o->val;
    if (key == "dbname") db = o->val;
  }
  PQconninfoFree(options);
  // Several hosts ("a,b" with ports "5432,5433", or one port for all) are written as libpq's
  // URI writes them, each host with its port: "a:5432,b:5433".
  const auto split = [](const std::string& list) {
    std::vector<std::string> parts;
    for (size_t start = 0;;) {
      const size_t comma = list.find(',', start);
      parts.push_back(list.substr(start, comma - start));
      if (comma == std::string::npos) return parts;
      start = comma + 1;
    }
  };
  const std::vector<std::string> hosts = split(host.empty() ? "localhost" : host);
  const std::vector<std::string> ports = split(port);
  const bool paired = ports.size() == hosts.size() || ports.size() == 1;
  std::string name = "postgresql://" + (user.empty() ? "" : user + "@");
  for (size_t i = 0; i < hosts.size(); ++i) {
    const std::string& p = ports.size() == hosts.size() ? ports[i] : ports[0];
    name += (i > 0 ? "," : "") + hosts[i] + (paired && !p.empty() ? ":" + p : "");
  }
  if (!paired) name += ":" + port;  // a count libpq refuses: shown as given
  return name + (db.empty() ? "" : "/" + db);
}

std::string ImmutableArchiveUri(const std::filesystem::path& path) {
  std::error_code error;
  std::string uri = "file:";
  for (char c : std::filesystem::absolute(path, error).string()) {
    if (c == '%' || c == '?' || c == '#') {
      static const char* kHex = "0123456789abcdef";
      uri += '%';
      uri += kHex[(c >> 4) & 15];
      uri += kHex[c & 15];
    } else {
      uri += c;
    }
  }
  return uri + "?immutable=1";
}

namespace storage {

// Checks a Motion before anything is written (house rule 10: user input ends in a Status).
Status ValidateForPut(const Motion& motion, std::string_view content_hash) {
  const std::string place = motion.name.empty() ? "motion" : motion.name;
  const auto bad = [&](const std::string& fault) { return Status::InvalidArgument(place, fault); };
  if (content_hash.empty()) return bad("empty content hash");
  if (!std::isfinite(motion.frame_rate_hz) || motion.frame_rate_hz <= 0) {
    char rate[32];
    std::snprintf(rate, sizeof(rate), "%g", motion.frame_rate_hz);
    return bad("frame rate " + std::string(rate) + " Hz is not positive");
  }
  if (motion.frame_count < 0) return bad("negative frame count");
  const Skeleton& skeleton = motion.skeleton;
  if (skeleton.joints.empty()) return bad("the skeleton has no joints");
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const Joint& joint = skeleton.joints[j];
    if (joint.parent < -1 || joint.parent >= j) {
      return bad("joint " + joint.name + " has parent " + std::to_string(joint.parent) +
                 ", which does not precede it");
    }
    for (double v : joint.offset) {
      if (!std::isfinite(v)) return bad("joint " + joint.name + " has a non-finite offset");
    }
  }
  const int64_t cols = 3 * static_cast<int64_t>(skeleton.joint_count());
  if (motion.positions.rows() != motion.frame_count || motion.positions.cols() != cols) {
    return bad("positions are " + std::to_string(motion.positions.rows()) + " x " +
               std::to_string(motion.positions.cols()) + ", expected " +
               std::to_string(motion.frame_count) + " x " + std::to_string(cols));
  }
  const size_t expected_channels =
      static_cast<size_t>(motion.frame_count) * static_cast<size_t>(skeleton.channel_count());
  if (motion.channels.size() != expected_channels) {
    return bad("channels hold " + std::to_string(motion.channels.size()) + " values, expected " +
               std::to_string(motion.frame_count) + " x " +
               std::to_string(skeleton.channel_count()) + " = " +
               std::to_string(expected_channels));
  }
  for (const auto& [key, value] : motion.labels) {
    if (key.empty()) return bad("a label has an empty key");
  }
  return Status::Ok();
}

Status ValidateSuggestion(const LabelSuggestion& row, std::string_view place) {
  const auto bad = [&](const std::string& fault) {
    return Status::InvalidArgument(
        place, "motion " + std::to_string(row.motion_id) + ": suggested label: " + fault);
  };
  if (row.key.empty()) return bad("empty key");
  if (row.label.value.empty()) return bad("empty value for key \"" + row.key + "\"");
  const double c = row.label.confidence;
  if (!std::isfinite(c) || c < 0 || c > 1) {
    char text[32];
    std::snprintf(text, sizeof(text), "%g", c);
    return bad("confidence " + std::string(text) + " of \"" + row.key + "\" is not in [0, 1]");
  }
  return Status::Ok();
}

Result<std::vector<StoredPreparation>> Backend::LoadSequencePrefixes(
    int64_t configuration_id, const std::vector<int64_t>& ids, size_t head_bytes,
    const Archive::PrefixLength& prefix_length) const {
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<StoredPreparation> rows,
                           LoadPreparations(configuration_id, &ids, true));
  for (StoredPreparation& row : rows) {
    const std::string_view blob = row.sequences;
    const size_t keep =
        std::min(blob.size(), prefix_length(blob.substr(0, head_bytes), blob.size()));
    row.sequences.resize(keep);
    row.summary.clear();
  }
  return rows;
}

Result<std::vector<PutGroupResult>> Backend::PutGroups(
    const std::vector<std::vector<PutRequest>>& groups) {
  MOCAPDB_RETURN_IF_ERROR(CheckWritable());
  std::vector<PutGroupResult> results(groups.size());
  for (size_t g = 0; g < groups.size(); ++g) {
    PutGroupResult& result = results[g];
    std::vector<int64_t> inserted;
    std::vector<int64_t> updated;
    for (size_t k = 0; k < groups[g].size(); ++k) {
      const PutRequest& request = groups[g][k];
      Result<PutResult> put = Put(*request.motion, request.content_hash, request.preparation);
      if (put.ok()) {
        if (put->kind == PutKind::kInserted) inserted.push_back(put->id);
        if (put->kind == PutKind::kUpdated) updated.push_back(put->id);
        result.puts.push_back(std::move(put).value());
        continue;
      }
      std::string undo;
      if (!inserted.empty()) {
        const Status removed = Remove(inserted);
        undo = removed.ok() ? "; the " + std::to_string(inserted.size()) +
                                  " motions stored before it were removed again"
                            : "; removing the motions stored before it failed: " +
                                  std::string(removed.message());
      }
      if (!updated.empty()) {
        undo += "; motion";
        for (size_t u = 0; u < updated.size(); ++u) {
          undo += (u == 0 ? " " : ", ") + std::to_string(updated[u]);
        }
        undo += " had been updated before it and keep their new frames";
      }
      result.status = Status(put.status().code(), std::string(put.status().message()) + undo, "");
      result.failed_motion = k;
      result.puts.clear();
      break;
    }
  }
  return results;
}

Result<int64_t> Backend::PutSuggestedLabels(const std::vector<LabelSuggestion>& /*rows*/) {
  return Status::NotSupported("suggested labels", "read-only archive");
}
Result<std::string> Backend::AcceptSuggestedLabel(int64_t /*id*/, std::string_view /*key*/) {
  return Status::NotSupported("suggested labels", "read-only archive");
}
Status Backend::RejectSuggestedLabel(int64_t /*id*/, std::string_view /*key*/) {
  return Status::NotSupported("suggested labels", "read-only archive");
}

bool ParseMotionId(std::string_view id_or_name, int64_t* id) {
  const char* end = id_or_name.data() + id_or_name.size();
  const auto [ptr, ec] = std::from_chars(id_or_name.data(), end, *id);
  return !id_or_name.empty() && ec == std::errc() && ptr == end;
}

}  // namespace storage

Archive::Archive(std::filesystem::path path, std::unique_ptr<storage::Backend> backend)
    : path_(std::move(path)), backend_(std::move(backend)) {}
Archive::Archive(Archive&& other) noexcept = default;
Archive& Archive::operator=(Archive&& other) noexcept = default;
Archive::~Archive() = default;

Result<Archive> Archive::Open(const std::filesystem::path& path, const OpenOptions& options) {
  const std::string location = path.string();
  if (IsPostgresLocation(location)) {
    std::string display;
    MOCAPDB_ASSIGN_OR_RETURN(std::unique_ptr<storage::Backend> backend,
                             storage::internal::PostgresBackend::Open(location, options, &display));
    return Archive(display, std::move(backend));
  }
  MOCAPDB_ASSIGN_OR_RETURN(std::unique_ptr<storage::Backend> backend,
                           storage::internal::SqliteBackend::Open(path, options));
  return Archive(path, std::move(backend));
}

Archive Archive::FromBackend(std::filesystem::path location,
                             std::unique_ptr<storage::Backend> backend) {
  return Archive(std::move(location), std::move(backend));
}

Result<PutResult> Archive::Put(const Motion& motion, std::string_view content_hash) {
  return backend_->Put(motion, content_hash, nullptr);
}
Result<PutResult> Archive::Put(const Motion& motion, std::string_view content_hash,
                               const StoredPreparation& preparation) {
  return backend_->Put(motion, content_hash, &preparation);
}
Result<std::vector<PutGroupResult>> Archive::PutGroups(
    const std::vector<std::vector<PutRequest>>& groups) {
  return backend_->PutGroups(groups);
}
Result<Configuration> Archive::SetCurrentConfiguration(std::string_view key) {
  return backend_->SetCurrentConfiguration(key);
}
Result<Configuration> Archive::CurrentConfiguration() const {
  return backend_->CurrentConfiguration();
}
Result<std::vector<Configuration>> Archive::Configurations() const {
  return backend_->Configurations();
}
Status Archive::PutPreparations(const std::vector<StoredPreparation>& rows) {
  return backend_->PutPreparations(rows);
}
Result<std::vector<int64_t>> Archive::MissingPreparations(int64_t configuration_id) const {
  return backend_->MissingPreparations(configuration_id);
}
Result<std::vector<StoredPreparation>> Archive::LoadPreparations(int64_t configuration_id,
                                                                 const std::vector<int64_t>* ids,
                                                                 bool with_sequences) const {
  return backend_->LoadPreparations(configuration_id, ids, with_sequences);
}
Result<std::vector<StoredPreparation>> Archive::LoadSequencePrefixes(
    int64_t configuration_id, const std::vector<int64_t>& ids, size_t head_bytes,
    const PrefixLength& prefix_length) const {
  return backend_->LoadSequencePrefixes(configuration_id, ids, head_bytes, prefix_length);
}
Status Archive::SaveIndex(const StoredIndex& index) { return backend_->SaveIndex(index); }
Result<StoredIndex> Archive::LoadIndex(int64_t configuration_id) const {
  return backend_->LoadIndex(configuration_id);
}
Status Archive::SaveWindowIndex(const std::vector<StoredIndex>& parts) {
  return backend_->SaveWindowIndex(parts);
}
Result<StoredIndex> Archive::LoadWindowIndexPart(int64_t configuration_id, int part) const {
  return backend_->LoadWindowIndexPart(configuration_id, part);
}
Result<std::vector<MotionInfo>> Archive::List(std::string_view where_sql) const {
  return backend_->List(where_sql);
}
Result<std::vector<int64_t>> Archive::ListIds(std::string_view where_sql) const {
  return backend_->ListIds(where_sql);
}
Result<std::map<std::string, std::vector<std::string>>> Archive::LabelValues() const {
  return backend_->LabelValues();
}
Result<int64_t> Archive::MotionCount() const { return backend_->MotionCount(); }
Result<MotionInfo> Archive::Info(int64_t id) const { return backend_->Info(id); }
Result<MotionInfo> Archive::Resolve(std::string_view id_or_name) const {
  return backend_->Resolve(id_or_name);
}
Result<Motion> Archive::Load(int64_t id) const { return backend_->Load(id); }
Status Archive::CheckWritable() const { return backend_->CheckWritable(); }
Status Archive::Remove(const std::vector<int64_t>& ids) { return backend_->Remove(ids); }
Status Archive::SetLabel(int64_t id, std::string_view key, std::string_view value) {
  return backend_->SetLabel(id, key, value);
}

Result<int64_t> Archive::PutSuggestedLabels(const std::vector<LabelSuggestion>& rows) {
  return backend_->PutSuggestedLabels(rows);
}
Result<std::string> Archive::AcceptSuggestedLabel(int64_t id, std::string_view key) {
  return backend_->AcceptSuggestedLabel(id, key);
}
Status Archive::RejectSuggestedLabel(int64_t id, std::string_view key) {
  return backend_->RejectSuggestedLabel(id, key);
}

int Archive::schema_version() const { return backend_->schema_version(); }
ArchiveKind Archive::kind() const { return backend_->kind(); }
int64_t Archive::motion_count() const {
  Result<int64_t> count = backend_->MotionCount();
  return count.ok() ? *count : -1;
}
sqlite3* Archive::raw_handle() const { return backend_->sqlite_handle(); }
void* Archive::postgres_handle() const { return backend_->postgres_handle(); }

}  // namespace mocapdb
