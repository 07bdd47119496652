// The archive consistency check (storage/archive_check.h): SQLite's own checks, then each motion's
// rows and blobs read straight from the tables (so that a damaged row is described, not just
// refused), then the current configuration's rows and index through the caller's hooks.
#include "storage/archive_check.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "storage/content_hash.h"
#include "storage/internal/pg_connection.h"
#include "storage/internal/statement.h"

namespace mocapdb {
namespace {

using storage::internal::Statement;

// Collects findings up to the limit.
class Findings {
 public:
  Findings(CheckReport* report, int limit) : report_(report), limit_(limit) {}
  void Add(CheckSeverity severity, std::string check, int64_t id, std::string name,
           std::string message) {
    if (static_cast<int>(report_->findings.size()) >= limit_) {
      report_->truncated = true;
      return;
    }
    report_->findings.push_back(
        {severity, std::move(check), id, std::move(name), std::move(message)});
  }
  void Error(std::string check, int64_t id, std::string name, std::string message) {
    Add(CheckSeverity::kError, std::move(check), id, std::move(name), std::move(message));
  }
  void Warning(std::string check, int64_t id, std::string name, std::string message) {
    Add(CheckSeverity::kWarning, std::move(check), id, std::move(name), std::move(message));
  }

 private:
  CheckReport* report_;
  int limit_;
};

// A status message without the "<archive path>: motion 12: " prefix the archive puts in front
// (the finding names the motion already).
std::string Fault(const Status& status, const std::string& path, int64_t id) {
  std::string text(status.message());
  const std::string prefixes[] = {path + ": motion " + std::to_string(id) + ": ", path + ": "};
  for (const std::string& prefix : prefixes) {
    if (text.compare(0, prefix.size(), prefix) == 0) return text.substr(prefix.size());
  }
  return text;
}

bool IsContentHashText(const std::string& hash) {
  if (hash.size() != 32) return false;
  for (char c : hash) {
    if (!((c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'))) return false;
  }
  return true;
}

// Runs a PRAGMA whose rows are problems (integrity_check's "ok" row is not one).
void PragmaRows(sqlite3* db, const std::string& place, const char* sql, const char* check,
                Findings* findings) {
  Result<Statement> stmt = Statement::Prepare(db, sql, place);
  if (!stmt.ok()) {
    findings->Error(check, 0, "", std::string(stmt.status().message()));
    return;
  }
  for (;;) {
    Result<bool> row = stmt->Step();
    if (!row.ok()) {
      findings->Error(check, 0, "", std::string(row.status().message()));
      return;
    }
    if (!*row) return;
    if (std::string(check) == "integrity") {
      const std::string text = stmt->ColumnText(0);
      if (text != "ok") findings->Error(check, 0, "", text);
    } else {
      // foreign_key_check: table, rowid, parent table, foreign key index.
      // WITHOUT ROWID tables (labels) give no rowid.
      const std::string row_text =
          stmt->ColumnIsNull(1) ? "a row" : "row " + std::to_string(stmt->ColumnInt64(1));
      findings->Error(check, 0, "",
                      "table " + stmt->ColumnText(0) + ": " + row_text +
                          " refers to a missing row of " + stmt->ColumnText(2));
    }
  }
}

struct MotionRow {
  int64_t id = 0;
  std::string name;
  std::string source;
  std::string content_hash;
  int64_t frames = 0;
  int64_t joints = 0;
  int64_t channels = 0;
  bool has_frames = false;
  int64_t positions_bytes = 0;
  int64_t channels_bytes = 0;
};

// The same rows from a PostgreSQL archive.
Result<std::vector<MotionRow>> ReadPostgresMotionRows(void* conn, const std::string& place) {
  MOCAPDB_ASSIGN_OR_RETURN(
      const storage::internal::PgResult r,
      storage::internal::PgExec(
          static_cast<PGconn*>(conn),
          "SELECT m.id, m.name, m.source, m.content_hash, m.frame_count, m.joint_count, "
          "m.channel_count, f.motion_id IS NOT NULL, octet_length(f.positions), "
          "octet_length(f.channels) FROM mocapdb.motions AS m LEFT JOIN mocapdb.frames AS f "
          "ON f.motion_id = m.id ORDER BY m.id",
          storage::internal::PgParams(), place));
  std::vector<MotionRow> rows(r.rows());
  for (int i = 0; i < r.rows(); ++i) {
    MotionRow& row = rows[i];
    row.id = r.Int64(i, 0);
    row.name = r.Text(i, 1);
    row.source = r.Text(i, 2);
    row.content_hash = r.Text(i, 3);
    row.frames = r.Int64(i, 4);
    row.joints = r.Int64(i, 5);
    row.channels = r.Int64(i, 6);
    row.has_frames = r.Int64(i, 7) != 0;
    row.positions_bytes = r.Int64(i, 8);
    row.channels_bytes = r.Int64(i, 9);
  }
  return rows;
}

Result<std::vector<MotionRow>> ReadMotionRows(sqlite3* db, const std::string& place) {
  MOCAPDB_ASSIGN_OR_RETURN(
      Statement stmt,
      Statement::Prepare(db,
                         "SELECT m.id, m.name, m.source, m.content_hash, m.frame_count, "
                         "m.joint_count, m.channel_count, f.motion_id IS NOT NULL, "
                         "length(f.positions), length(f.channels) "
                         "FROM motions AS m LEFT JOIN frames AS f ON f.motion_id = m.id "
                         "ORDER BY m.id",
                         place));
  std::vector<MotionRow> rows;
  for (;;) {
    MOCAPDB_ASSIGN_OR_RETURN(const bool more, stmt.Step());
    if (!more) break;
    MotionRow r;
    r.id = stmt.ColumnInt64(0);
    r.name = stmt.ColumnText(1);
    r.source = stmt.ColumnText(2);
    r.content_hash = stmt.ColumnText(3);
    r.frames = stmt.ColumnInt64(4);
    r.joints = stmt.ColumnInt64(5);
    r.channels = stmt.ColumnInt64(6);
    r.has_frames = stmt.ColumnInt64(7) != 0;
    r.positions_bytes = stmt.ColumnInt64(8);
    r.channels_bytes = stmt.ColumnInt64(9);
    rows.push_back(std::move(r));
  }
  return rows;
}

// Checks one motion's own rows; true when its data is sound enough to hand to the hooks.
bool CheckMotion(const Archive& archive, const MotionRow& row, const ArchiveCheckOptions& options,
                 Findings* findings, Motion* loaded) {
  const std::string path = archive.path().string();
  if (!IsContentHashText(row.content_hash)) {
    findings->Error("content_hash", row.id, row.name,
                    "content hash \"" + row.content_hash + "\" is not 32 lower-case hex digits");
  }
  if (row.frames < 0 || row.joints <= 0 || row.channels < 0) {
    findings->Error("motion", row.id, row.name,
                    "impossible counts: " + std::to_string(row.frames) + " frames, " +
                        std::to_string(row.joints) + " joints, " + std::to_string(row.channels) +
                        " channels");
    return false;
  }
  if (!row.has_frames) {
    findings->Error("frames", row.id, row.name, "no frames row");
    return false;
  }
  bool sound = true;
  const int64_t want_positions = row.frames * 3 * row.joints * 4;
  const int64_t want_channels = row.frames * row.channels * 4;
  if (row.positions_bytes != want_positions) {
    findings->Error("frames", row.id, row.name,
                    "positions blob has " + std::to_string(row.positions_bytes) +
                        " bytes, expected " + std::to_string(want_positions));
    sound = false;
  }
  if (row.channels_bytes != want_channels) {
    findings->Error("frames", row.id, row.name,
                    "channels blob has " + std::to_string(row.channels_bytes) +
                        " bytes, expected " + std::to_string(want_channels));
    sound = false;
  }
  if (!sound) return false;
  Result<Motion> motion = archive.Load(row.id);
  if (!motion.ok()) {
    // Sizes passed, so what Load refuses is the skeleton (missing, malformed or disagreeing).
    const std::string fault = motion.status().IsNotFound() ? "its skeleton row is missing"
                                                           : Fault(motion.status(), path, row.id);
    findings->Error("motion", row.id, row.name, fault);
    return false;
  }
  // NaN is a gap in marker data (a motion without channels: its positions are the data); a
  // motion with channels has positions from forward kinematics, which have no gaps.
  if (motion->positions.array().isInf().any()) {
    findings->Error("frames", row.id, row.name, "positions hold an infinite value");
    sound = false;
  } else if (!motion->channels.empty() && motion->positions.array().isNaN().any()) {
    findings->Error("frames", row.id, row.name,
                    "positions hold a NaN, but the motion has channels (forward kinematics "
                    "leaves no gaps)");
    sound = false;
  }
  for (double v : motion->channels) {
    if (!std::isfinite(v)) {
      findings->Error("frames", row.id, row.name, "channels hold a NaN or infinite value");
      sound = false;
      break;
    }
  }
  if (!(motion->frame_rate_hz > 0) || !std::isfinite(motion->frame_rate_hz)) {
    findings->Error("motion", row.id, row.name,
                    "frame rate " + std::to_string(motion->frame_rate_hz) + " is not positive");
    sound = false;
  }
  if (options.verify_sources && !row.source.empty()) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(row.source, ec)) {
      std::ifstream in(row.source, std::ios::binary);
      std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      if (in.bad()) {
        findings->Warning("source", row.id, row.name, row.source + ": could not be read");
      } else if (ContentHash(bytes) != row.content_hash) {
        findings->Warning("source", row.id, row.name,
                          row.source + " has changed since it was imported");
      }
    }
  }
  if (sound) *loaded = std::move(motion).value();
  return sound;
}

}  // namespace

const char* CheckSeverityName(CheckSeverity severity) {
  return severity == CheckSeverity::kError ? "error" : "warning";
}

bool CheckReport::healthy() const { return errors() == 0; }

int CheckReport::errors() const {
  int n = 0;
  for (const CheckFinding& f : findings) n += f.severity == CheckSeverity::kError;
  return n;
}

int CheckReport::warnings() const { return static_cast<int>(findings.size()) - errors(); }

Result<CheckReport> CheckArchive(const Archive& archive, const ArchiveCheckOptions& options) {
  CheckReport report;
  Findings findings(&report, options.max_findings > 0 ? options.max_findings : 1);
  sqlite3* db = archive.raw_handle();
  const std::string place = archive.path().string() + ": check";

  // 1. SQLite's structure. A database too damaged to read its tables ends the check here.
  // PostgreSQL enforces its foreign keys itself, and its pages are checked by the server's own
  // tools (pg_amcheck), which need more than an archive user's privileges.
  if (db != nullptr) {
    PragmaRows(db, place, "PRAGMA integrity_check", "integrity", &findings);
    PragmaRows(db, place, "PRAGMA foreign_key_check", "foreign_key", &findings);
  }

  // 2. Every motion's own data.
  Result<std::vector<MotionRow>> rows =
      db != nullptr ? ReadMotionRows(db, place)
                    : ReadPostgresMotionRows(archive.postgres_handle(), place);
  if (!rows.ok()) {
    if (rows.status().IsBusy() || rows.status().IsIOError()) return rows.status();
    findings.Error("motion", 0, "",
                   "the motions cannot be read: " + std::string(rows.status().message()));
    return report;
  }
  report.motions = static_cast<int64_t>(rows->size());

  // 3. The current configuration (none yet is not damage: the first search session sets one).
  Result<Configuration> current = archive.CurrentConfiguration();
  bool have_config = current.ok();
  if (!current.ok() && !current.status().IsNotFound()) {
    findings.Error(
        "configuration", 0, "",
        "the current configuration cannot be read: " + std::string(current.status().message()));
  }
  if (have_config) {
    report.configuration_id = current->id;
    report.configuration_key = current->key;
    if (options.check_configuration) {
      const Status status = options.check_configuration(*current);
      if (!status.ok()) {
        findings.Error("configuration", 0, "", std::string(status.message()));
        have_config = false;  // rows made for an unreadable key cannot be judged
      }
    }
  }

  std::vector<int64_t> all_ids;
  std::vector<std::vector<float>> all_summaries;
  for (const MotionRow& row : *rows) {
    Motion motion;
    const bool sound = CheckMotion(archive, row, options, &findings, &motion);
    if (!have_config) continue;
    const std::vector<int64_t> one = {row.id};
    Result<std::vector<StoredPreparation>> prepared =
        archive.LoadPreparations(current->id, &one, /*with_sequences=*/true);
    if (!prepared.ok()) {
      findings.Error("preparation", row.id, row.name,
                     Fault(prepared.status(), archive.path().string(), row.id));
      continue;
    }
    if (prepared->empty()) {
      findings.Warning("preparation", row.id, row.name,
                       "not prepared for the current configuration (mocapdb reindex adds it)");
      continue;
    }
    const StoredPreparation& stored = prepared->front();
    ++report.preparations_checked;
    bool row_ok = true;
    if (stored.summary.empty()) {
      findings.Error("preparation", row.id, row.name, "empty summary vector");
      row_ok = false;
    }
    for (float v : stored.summary) {
      if (!std::isfinite(v)) {
        findings.Error("preparation", row.id, row.name, "summary holds a NaN or infinite value");
        row_ok = false;
        break;
      }
    }
    if (sound && row_ok && options.check_preparation) {
      const Status status = options.check_preparation(motion, stored);
      if (!status.ok()) {
        findings.Error("preparation", row.id, row.name, std::string(status.message()));
      }
    }
    all_ids.push_back(row.id);
    all_summaries.push_back(stored.summary);
  }
  // Motions of several joint layouts (rigs) are allowed: the persisted index holds the largest
  // layout's (the one with most motions; the shortest summary on ties), as search::SearchSession
  // builds it; the others are indexed in memory when a session opens.
  std::map<size_t, size_t> layout_sizes;
  for (const auto& summary : all_summaries) ++layout_sizes[summary.size()];
  size_t main_length = 0, main_size = 0;
  for (const auto& [length, count] : layout_sizes) {
    if (count > main_size) main_length = length, main_size = count;
  }
  std::vector<int64_t> summary_ids;
  std::vector<std::vector<float>> summaries;
  for (size_t i = 0; i < all_ids.size(); ++i) {
    if (all_summaries[i].size() != main_length) continue;
    summary_ids.push_back(all_ids[i]);
    summaries.push_back(std::move(all_summaries[i]));
  }

  // 4. The persisted index of the current configuration. A missing one is rebuilt by the next
  // search session: a warning only when there are motions to index.
  if (have_config) {
    Result<StoredIndex> index = archive.LoadIndex(current->id);
    if (!index.ok()) {
      if (!index.status().IsNotFound()) {
        findings.Error("index", 0, "", std::string(index.status().message()));
      } else if (!summary_ids.empty()) {
        findings.Warning("index", 0, "", "no stored index (the next query or import builds it)");
      }
    } else {
      report.index_checked = true;
      bool stale = false;
      std::string note;
      if (options.check_index) {
        const Status status = options.check_index(*index, summary_ids, summaries, &stale, &note);
        if (!status.ok()) findings.Error("index", 0, "", std::string(status.message()));
      } else if (index->points != static_cast<int64_t>(summary_ids.size())) {
        stale = true;
      }
      if (stale) {
        findings.Warning("index", 0, "",
                         note.empty()
                             ? "stored index holds " + std::to_string(index->points) +
                                   " points, the archive " + std::to_string(summary_ids.size()) +
                                   " prepared motions (the next query or import "
                                   "updates it)"
                             : note);
      }
    }
  }

  // 5. The window index of partial queries, when one is stored (parts 0, 1, ... in order).
  if (have_config && options.check_window_index) {
    std::vector<StoredIndex> parts;
    for (int part = 0;; ++part) {
      Result<StoredIndex> stored = archive.LoadWindowIndexPart(current->id, part);
      if (!stored.ok()) {
        if (!stored.status().IsNotFound()) {
          findings.Error("window_index", 0, "", std::string(stored.status().message()));
          parts.clear();
        }
        break;
      }
      parts.push_back(std::move(stored).value());
    }
    if (!parts.empty()) {
      report.window_index_checked = true;
      bool stale = false;
      std::string note;
      const Status status =
          options.check_window_index(parts, summary_ids, summaries, &stale, &note);
      if (!status.ok()) findings.Error("window_index", 0, "", std::string(status.message()));
      if (status.ok() && stale) findings.Warning("window_index", 0, "", note);
    }
  }
  return report;
}

}  // namespace mocapdb
