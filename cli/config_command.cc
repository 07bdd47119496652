// `mocapdb config DB [flags]` shows the archive's current search configuration (preparation and
// summary options, with how many motions have its sequences) or, with preparation or summary
// flags, makes a new one current. The flags describe the whole new configuration relative to the
// defaults (not to the current one), so the same command line always gives the same
// configuration. Stored sequences of other configurations become stale: kept (switching back
// reuses them), never used; `mocapdb reindex DB` computes the new ones.
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "search/configuration.h"

namespace mocapdb::cli {
namespace {

Result<search::SearchConfig> ConfigFromFlags(const ConfigOptions& options) {
  search::SearchConfig config = search::DefaultSearchConfig();
  if (options.reset) return config;
  MOCAPDB_ASSIGN_OR_RETURN(config.prepare, ToPrepareOptions(options.prepare));
  if (options.summary == "statistics") {
    config.summary.kind = engine::SummaryKind::kStatistics;
  } else if (options.summary == "paa") {
    config.summary.kind = engine::SummaryKind::kPiecewiseAggregate;
  } else if (!options.summary.empty()) {
    return Status::InvalidArgument("--summary " + options.summary, "expected paa or statistics");
  }
  if (options.segments != 0) {
    if (config.summary.kind != engine::SummaryKind::kPiecewiseAggregate) {
      return Status::InvalidArgument("--segments", "applies to --summary paa only");
    }
    config.summary.segments = options.segments;
  }
  if (Status s = engine::ValidateSummaryOptions(config.summary); !s.ok()) return s;
  return config;
}

}  // namespace

int RunConfig(const ConfigOptions& options) {
  const bool change = options.set || options.reset;
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/true);
  if (!archive.ok() && !change && archive.status().IsNotSupported()) {
    archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  }
  if (!archive.ok()) return Fail(archive.status());
  Result<search::CurrentConfig> before = search::EnsureCurrentConfiguration(&*archive, !change);
  bool changed = false;
  if (change) {
    Result<search::SearchConfig> wanted = ConfigFromFlags(options);
    if (!wanted.ok()) return Fail(wanted.status());
    changed = !before.ok() || !(before->config == *wanted);
    Result<search::CurrentConfig> set = search::SetConfiguration(&*archive, *wanted);
    if (!set.ok()) return Fail(set.status());
  } else if (!before.ok()) {
    return Fail(before.status());
  }
  Result<Configuration> current = archive->CurrentConfiguration();
  if (!current.ok()) return Fail(current.status());
  Result<std::vector<Configuration>> all = archive->Configurations();
  if (!all.ok()) return Fail(all.status());
  Result<search::SearchConfig> parsed = search::ParseConfigurationKey(current->key);
  if (!parsed.ok()) return Fail(parsed.status());
  const int64_t motions = archive->motion_count();
  const int64_t missing = motions - current->prepared;

  Status written;
  if (options.output.json) {
    nlohmann::json configs = nlohmann::json::array();
    for (const Configuration& c : *all) {
      configs.push_back({{"id", c.id},
                         {"key", c.key},
                         {"created_at", c.created_at},
                         {"current", c.current},
                         {"prepared", c.prepared},
                         {"stale", !c.current}});
    }
    nlohmann::json out = {{"archive", ArchiveDisplayName(options.archive)},
                          {"configuration",
                           {{"id", current->id},
                            {"key", current->key},
                            {"prepare", engine::PrepareOptionsKey(parsed->prepare)},
                            {"summary", search::SummaryName(parsed->summary)},
                            {"created_at", current->created_at}}},
                          {"changed", changed},
                          {"motions", motions},
                          {"prepared", current->prepared},
                          {"missing", missing},
                          {"configurations", std::move(configs)}};
    written = WriteJson(out, options.output.out);
  } else {
    std::string text = "configuration " + std::to_string(current->id) +
                       (changed ? " (now current)" : " (current)") + "\n" +
                       "  prepare: " + engine::PrepareOptionsKey(parsed->prepare) + "\n" +
                       "  summary: " + search::SummaryName(parsed->summary) + "\n" +
                       "  motions: " + std::to_string(motions) + ", prepared " +
                       std::to_string(current->prepared) + ", missing " + std::to_string(missing) +
                       "\n";
    if (all->size() > 1) {
      Table table({"id", "prepared", "state", "key"}, {0, 1});
      for (const Configuration& c : *all) {
        table.AddRow({std::to_string(c.id), std::to_string(c.prepared),
                      c.current ? "current" : "stale", c.key});
      }
      text += table.Render();
    }
    if (missing > 0) {
      text += "run `mocapdb reindex " + ArchiveDisplayName(options.archive) +
              "` to prepare the missing motions\n";
    }
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
