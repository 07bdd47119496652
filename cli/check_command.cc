// `mocapdb check DB`: verifies an archive (storage/archive_check.h) and prints what is wrong, one
// finding a row (or --json). Here the storage-level check gets the engine's hooks: each stored
// preparation must decode (engine::DecodePrepared) and, unless --quick, equal a fresh preparation
// of the stored motion with the current configuration; the stored coarse index must decode
// (engine::CoarseIndex::Deserialize) and agree with its own fingerprint, and is reported stale
// when the summaries changed since it was saved. Exit 0 when there is no error (warnings allowed),
// 5 (kExitCorruption) when there is one. The archive is opened read-only and never modified.
#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "engine/coarse_index.h"
#include "engine/prepared_codec.h"
#include "engine/summary.h"
#include "engine/window_index.h"
#include "search/configuration.h"
#include "storage/archive_check.h"

namespace mocapdb::cli {
namespace {

// Values stored as float32 and re-derived from float32 positions: equal up to rounding.
bool Close(float a, float b) {
  return std::fabs(a - b) <= 1e-4f * (1.0f + std::max(std::fabs(a), std::fabs(b)));
}

// "" when equal, else what differs first.
std::string CompareSequences(const char* what, const engine::FeatureSequence& stored,
                             const engine::FeatureSequence& fresh) {
  const std::string name(what);
  if (stored.length() != fresh.length() || stored.dims() != fresh.dims()) {
    return name + " are " + std::to_string(stored.length()) + " x " +
           std::to_string(stored.dims()) + ", the configuration gives " +
           std::to_string(fresh.length()) + " x " + std::to_string(fresh.dims());
  }
  if (stored.frames != fresh.frames) return name + ": keypoint frames differ";
  for (int r = 0; r < stored.length(); ++r) {
    for (int c = 0; c < stored.dims(); ++c) {
      if (!Close(stored.features(r, c), fresh.features(r, c))) {
        return name + " differ at row " + std::to_string(r) + ", column " + std::to_string(c) +
               ": stored " + std::to_string(stored.features(r, c)) + ", expected " +
               std::to_string(fresh.features(r, c));
      }
    }
  }
  return "";
}

struct Hooks {
  search::SearchConfig config;
  bool config_ok = false;
  bool quick = false;
};

Status CheckPreparation(const Hooks& hooks, const Motion& motion, const StoredPreparation& row) {
  Result<engine::Prepared> stored = engine::DecodePrepared(row.sequences);
  if (!stored.ok()) return stored.status();
  if (!hooks.config_ok) return Status::Ok();
  // The summary's length follows from its own sequences' layout (motions of several rigs may
  // share an archive, so lengths may differ between motions, never within one).
  const size_t expected =
      static_cast<size_t>(engine::SummaryLength(hooks.config.summary, stored->poses.dims()));
  if (row.summary.size() != expected) {
    return Status::Corruption("", "summary has " + std::to_string(row.summary.size()) +
                                      " values, its sequences (" +
                                      std::to_string(stored->poses.dims()) +
                                      " values per pose) give " + std::to_string(expected));
  }
  if (hooks.quick) return Status::Ok();
  Result<search::PreparedForStorage> fresh =
      search::PrepareForStorage(motion, hooks.config, row.configuration_id);
  if (!fresh.ok()) {
    return Status::Corruption("",
                              "the motion no longer prepares with the current "
                              "configuration: " +
                                  std::string(fresh.status().message()));
  }
  const std::string stale = "stored sequences do not match the current configuration: ";
  if (stored->joints != fresh->prepared.joints) {
    return Status::Corruption("", stale + "joint selection differs");
  }
  std::string diff = CompareSequences("poses", stored->poses, fresh->prepared.poses);
  if (diff.empty()) diff = CompareSequences("features", stored->features, fresh->prepared.features);
  if (!diff.empty()) return Status::Corruption("", stale + diff);
  if (row.summary.size() != fresh->row.summary.size()) {
    return Status::Corruption("", "summary has " + std::to_string(row.summary.size()) +
                                      " values, the configuration gives " +
                                      std::to_string(fresh->row.summary.size()));
  }
  for (size_t i = 0; i < row.summary.size(); ++i) {
    if (!Close(row.summary[i], fresh->row.summary[i])) {
      return Status::Corruption("", "summary value " + std::to_string(i) + " differs: stored " +
                                        std::to_string(row.summary[i]) + ", expected " +
                                        std::to_string(fresh->row.summary[i]));
    }
  }
  return Status::Ok();
}

Status CheckIndex(const StoredIndex& index, const std::vector<int64_t>& ids,
                  const std::vector<std::vector<float>>& summaries, bool* stale,
                  std::string* note) {
  Result<engine::CoarseIndex> loaded = engine::CoarseIndex::Deserialize(index.data, {});
  if (!loaded.ok()) {
    return Status::Corruption(
        "", "stored index does not decode: " + std::string(loaded.status().message()));
  }
  if (loaded->Fingerprint() != index.fingerprint) {
    return Status::Corruption("", "stored index content disagrees with its fingerprint");
  }
  if (loaded->size() != index.points) {
    return Status::Corruption("", "stored index holds " + std::to_string(loaded->size()) +
                                      " points, its row says " + std::to_string(index.points));
  }
  const size_t length = summaries.empty() ? 0 : summaries[0].size();
  for (const auto& s : summaries) {
    if (s.size() != length) return Status::Ok();  // reported per motion already
  }
  Eigen::MatrixXf points(static_cast<Eigen::Index>(ids.size()), static_cast<Eigen::Index>(length));
  for (size_t i = 0; i < summaries.size(); ++i) {
    for (size_t j = 0; j < length; ++j) {
      points(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = summaries[i][j];
    }
  }
  if (engine::CoarseIndex::FingerprintOf(ids, points) != loaded->Fingerprint()) {
    int missing = 0;
    for (int64_t id : ids) missing += !loaded->Contains(id);
    *stale = true;
    *note = "stored index is out of date: it holds " + std::to_string(loaded->size()) +
            " points, " + std::to_string(missing) + " of the " + std::to_string(ids.size()) +
            " prepared motions missing (the next query or import updates it)";
  }
  return Status::Ok();
}

Status CheckWindowIndex(const std::vector<StoredIndex>& parts, const std::vector<int64_t>& ids,
                        const std::vector<std::vector<float>>& summaries, bool* stale,
                        std::string* note) {
  const engine::CoarseIndexOptions search = engine::WindowIndexOptions{}.index;
  Result<engine::WindowIndex> loaded = engine::WindowIndex::Deserialize(parts[0].data, search);
  if (!loaded.ok()) {
    return Status::Corruption(
        "", "stored window index does not decode: " + std::string(loaded.status().message()));
  }
  if (static_cast<int>(parts.size()) != 1 + loaded->scales()) {
    return Status::Corruption("", "stored window index has " + std::to_string(parts.size()) +
                                      " parts, its header names " +
                                      std::to_string(1 + loaded->scales()));
  }
  for (int s = 0; s < loaded->scales(); ++s) {
    if (parts[1 + s].fingerprint != parts[0].fingerprint) {
      return Status::Corruption("", "stored window index scale " + std::to_string(s) +
                                        " is of another save than its header");
    }
    const Status scale = loaded->LoadScale(s, parts[1 + s].data);
    if (!scale.ok()) {
      return Status::Corruption(
          "", "stored window index does not decode: " + std::string(scale.message()));
    }
  }
  if (loaded->Fingerprint() != parts[0].fingerprint) {
    return Status::Corruption("", "stored window index content disagrees with its fingerprint");
  }
  if (loaded->windows() != parts[0].points) {
    return Status::Corruption("", "stored window index holds " + std::to_string(loaded->windows()) +
                                      " windows, its row says " + std::to_string(parts[0].points));
  }
  std::vector<uint64_t> hashes;
  for (const auto& summary : summaries) {
    hashes.push_back(engine::SummaryHash(summary.data(), summary.size()));
  }
  if (engine::WindowIndex::FingerprintOf(ids, hashes) != loaded->Fingerprint()) {
    *stale = true;
    *note = "stored window index is out of date: it lists " + std::to_string(loaded->motions()) +
            " motions, the archive has " + std::to_string(ids.size()) +
            " prepared (the next partial query updates it)";
  }
  return Status::Ok();
}

}  // namespace

int RunCheck(const CheckOptions& options) {
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  if (!archive.ok()) return Fail(archive.status());

  Hooks hooks;
  hooks.quick = options.quick;
  ArchiveCheckOptions check;
  check.verify_sources = options.sources;
  check.check_configuration = [&hooks](const Configuration& configuration) {
    Result<search::SearchConfig> parsed = search::ParseConfigurationKey(configuration.key);
    if (!parsed.ok()) return parsed.status();
    hooks.config = *parsed;
    hooks.config_ok = true;
    return Status::Ok();
  };
  check.check_preparation = [&hooks](const Motion& motion, const StoredPreparation& row) {
    return CheckPreparation(hooks, motion, row);
  };
  check.check_index = CheckIndex;
  check.check_window_index = CheckWindowIndex;
  Result<CheckReport> report = CheckArchive(*archive, check);
  if (!report.ok()) return Fail(report.status());

  Status written;
  if (options.output.json) {
    nlohmann::json findings = nlohmann::json::array();
    for (const CheckFinding& f : report->findings) {
      findings.push_back({{"severity", CheckSeverityName(f.severity)},
                          {"check", f.check},
                          {"motion_id", f.motion_id},
                          {"motion_name", f.motion_name},
                          {"message", f.message}});
    }
    nlohmann::json out = {
        {"archive", ArchiveDisplayName(options.archive)},
        {"healthy", report->healthy()},
        {"motions", report->motions},
        {"configuration", {{"id", report->configuration_id}, {"key", report->configuration_key}}},
        {"preparations_checked", report->preparations_checked},
        {"index_checked", report->index_checked},
        {"window_index_checked", report->window_index_checked},
        {"errors", report->errors()},
        {"warnings", report->warnings()},
        {"truncated", report->truncated},
        {"findings", std::move(findings)}};
    written = WriteJson(out, options.output.out);
  } else {
    std::string text;
    if (!report->findings.empty()) {
      Table table({"severity", "check", "motion", "message"});
      for (const CheckFinding& f : report->findings) {
        const std::string motion =
            f.motion_id == 0 ? "-" : std::to_string(f.motion_id) + " " + f.motion_name;
        table.AddRow({CheckSeverityName(f.severity), f.check, motion, f.message});
      }
      text = table.Render();
    }
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%s: %lld motions, %lld preparations, index %s; %d errors, %d warnings%s\n",
                  report->healthy() ? "healthy" : "DAMAGED",
                  static_cast<long long>(report->motions),
                  static_cast<long long>(report->preparations_checked),
                  report->index_checked ? "checked" : "not stored", report->errors(),
                  report->warnings(), report->truncated ? " (list truncated)" : "");
    text += line;
    written = WriteOutput(text, options.output.out);
  }
  if (!written.ok()) return Fail(written);
  return report->healthy() ? kExitOk : kExitCorruption;
}

}  // namespace mocapdb::cli
