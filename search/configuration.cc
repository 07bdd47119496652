// Search configurations: see configuration.h.
#include "search/configuration.h"

#include <charconv>

#include "engine/canonical_skeleton.h"
#include "engine/joint_selection.h"
#include "engine/prepared_codec.h"

namespace mocapdb::search {
namespace {

constexpr std::string_view kPlace = "configuration key";
constexpr std::string_view kVersionPart = "search=1|prepare:";
constexpr std::string_view kSummaryPart = "|summary:";

}  // namespace

SearchConfig DefaultSearchConfig() {
  SearchConfig config;
  config.summary.kind = engine::SummaryKind::kPiecewiseAggregate;
  config.summary.segments = 5;
  return config;
}

std::string SummaryName(const engine::SummaryOptions& summary) {
  if (summary.kind == engine::SummaryKind::kStatistics) return "statistics";
  return "paa:" + std::to_string(summary.segments);
}

std::string ConfigurationKey(const SearchConfig& config) {
  std::string summary = config.summary.kind == engine::SummaryKind::kStatistics
                            ? "kind=statistics"
                            : "kind=paa,segments=" + std::to_string(config.summary.segments);
  return std::string(kVersionPart) + engine::PrepareOptionsKey(config.prepare) +
         std::string(kSummaryPart) + summary;
}

Result<SearchConfig> ParseConfigurationKey(std::string_view key) {
  if (!key.starts_with(kVersionPart)) {
    return Status::InvalidArgument(
        kPlace, "expected it to start with \"" + std::string(kVersionPart) + "\"");
  }
  const size_t summary_at = key.rfind(kSummaryPart);
  if (summary_at == std::string_view::npos || summary_at < kVersionPart.size()) {
    return Status::InvalidArgument(kPlace, "no summary part");
  }
  SearchConfig config;
  Result<engine::PrepareOptions> prepare = engine::ParsePrepareOptionsKey(
      key.substr(kVersionPart.size(), summary_at - kVersionPart.size()));
  if (!prepare.ok()) return prepare.status().WithContext(kPlace);
  config.prepare = *prepare;
  const std::string_view summary = key.substr(summary_at + kSummaryPart.size());
  constexpr std::string_view kPaa = "kind=paa,segments=";
  if (summary == "kind=statistics") {
    config.summary.kind = engine::SummaryKind::kStatistics;
    config.summary.segments = engine::SummaryOptions{}.segments;
  } else if (summary.starts_with(kPaa)) {
    const std::string_view digits = summary.substr(kPaa.size());
    int segments = 0;
    const auto [ptr, ec] = std::from_chars(digits.data(), digits.data() + digits.size(), segments);
    if (ec != std::errc() || ptr != digits.data() + digits.size()) {
      return Status::InvalidArgument(kPlace, "bad segment count \"" + std::string(digits) + "\"");
    }
    config.summary.kind = engine::SummaryKind::kPiecewiseAggregate;
    config.summary.segments = segments;
  } else {
    return Status::InvalidArgument(kPlace, "bad summary part \"" + std::string(summary) + "\"");
  }
  if (Status s = engine::ValidateSummaryOptions(config.summary); !s.ok()) {
    return s.WithContext(kPlace);
  }
  return config;
}

Result<CurrentConfig> EnsureCurrentConfiguration(Archive* archive, bool writable) {
  Result<Configuration> current = archive->CurrentConfiguration();
  if (!current.ok()) {
    if (!current.status().IsNotFound()) return current.status();
    if (!writable) {
      const std::string path = archive->path().string();
      return Status::NotFound(path,
                              "no current configuration: open it writable once (e.g. run "
                              "`mocapdb reindex " +
                                  path + "`)");
    }
    return SetConfiguration(archive, DefaultSearchConfig());
  }
  Result<SearchConfig> config = ParseConfigurationKey(current->key);
  if (!config.ok()) {
    return Status::Corruption(
        archive->path().string() + ": configuration " + std::to_string(current->id),
        config.status().message());
  }
  return CurrentConfig{std::move(current).value(), std::move(config).value()};
}

Result<CurrentConfig> SetConfiguration(Archive* archive, const SearchConfig& config) {
  MOCAPDB_RETURN_IF_ERROR(engine::ValidatePrepareOptions(config.prepare));
  MOCAPDB_RETURN_IF_ERROR(engine::ValidateSummaryOptions(config.summary));
  MOCAPDB_ASSIGN_OR_RETURN(Configuration stored,
                           archive->SetCurrentConfiguration(ConfigurationKey(config)));
  return CurrentConfig{std::move(stored), config};
}

MotionPreparation PreparationFor(const Skeleton& skeleton, const engine::PrepareOptions& options) {
  MotionPreparation out{options, options.canonical ? "canonical" : "rig-only"};
  if (options.canonical && !engine::MapToCanonical(skeleton, options.rig_tables).ok()) {
    out.options.canonical = false;
    out.options.rig_tables.clear();
    out.comparison = "rig-only";
  }
  if (!out.options.canonical && out.options.trajectory_weight > 0) {
    std::pair<int, int> sides = engine::FindHipPair(skeleton);
    if (sides.first < 0 || sides.second < 0) sides = engine::FindShoulderPair(skeleton);
    if (sides.first < 0 || sides.second < 0) {
      out.options.trajectory_weight = 0;
      out.comparison += ", no root trajectory";
    }
  }
  if (out.options.rotation_weight > 0 && !engine::HasRotationColumns(skeleton, out.options)) {
    out.options.rotation_weight = 0;
    if (!out.options.canonical) out.comparison += ", no joint rotations";
  }
  return out;
}

Result<PreparedForStorage> PrepareForStorage(const Motion& motion, const SearchConfig& config,
                                             int64_t configuration_id) {
  PreparedForStorage out;
  MOCAPDB_ASSIGN_OR_RETURN(
      out.prepared,
      engine::Prepare(motion, PreparationFor(motion.skeleton, config.prepare).options));
  const Eigen::VectorXf summary = engine::SummaryVector(out.prepared.poses, config.summary);
  out.row.configuration_id = configuration_id;
  out.row.sequences = engine::EncodePrepared(out.prepared);
  out.row.summary.assign(summary.data(), summary.data() + summary.size());
  return out;
}

}  // namespace mocapdb::search
