// `mocapdb eval DB --label KEY`: the paper's Experiment 1 (leave-one-out nearest neighbour) or
// Experiment 2 (partial matching in composites) on every motion of an archive that has the label,
// prepared with the shared preparation flags, for each measure asked. The experiments themselves
// are engine/evaluation.h; this file loads, prepares and prints (table or JSON).
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "engine/evaluation.h"
#include "engine/prepare.h"
#include "engine/scorer.h"
#include "storage/archive.h"

namespace mocapdb::cli {
namespace {

// The measure a query uses when none is named (A-LTK: the paper's, and the cheapest).
constexpr engine::Measure kDefaultMeasure = engine::Measure::kAltk;

Result<std::vector<engine::Measure>> ParseMeasures(const std::string& text) {
  std::vector<engine::Measure> out;
  std::stringstream in(text);
  std::string name;
  while (std::getline(in, name, ',')) {
    if (name.empty()) continue;
    Result<engine::Measure> m = engine::ParseMeasure(name);
    if (!m.ok()) return m.status().WithContext("--measure");
    if (std::find(out.begin(), out.end(), *m) == out.end()) out.push_back(*m);
  }
  if (out.empty()) {
    return Status::InvalidArgument("--measure", "expected one or more of altk, dtw, amss");
  }
  return out;
}

std::string ConfusionText(const std::vector<engine::Confusion>& confusions, size_t at_most) {
  std::string text;
  for (size_t i = 0; i < confusions.size() && i < at_most; ++i) {
    if (i > 0) text += ", ";
    text += confusions[i].truth + "->" + confusions[i].predicted + " " +
            std::to_string(confusions[i].count);
  }
  return text.empty() ? "-" : text;
}

// Who the motions of an experiment are, for naming its mistakes.
struct MotionNames {
  std::vector<int64_t> ids;
  std::vector<std::string> names;
};

// Every wrong answer of `r`: the query and the motion whose label was predicted (for
// composites also the composite's index), in query order.
// `seed_of` (repeated composites): the seed of each pooled answer, added as "seed"; empty: none.
nlohmann::json MistakesJson(const engine::ExperimentResult& r,
                            const std::vector<engine::LabelledMotion>& motions,
                            const MotionNames& who, bool composite,
                            const std::vector<uint64_t>& seed_of = {}) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t i = 0; i < r.query_indices.size(); ++i) {
    if (r.right[i]) continue;
    const int q = r.query_indices[i];
    const int p = r.predicted_motions[i];
    nlohmann::json m = {{"query_id", who.ids[q]},    {"query", who.names[q]},
                        {"truth", motions[q].label}, {"predicted_id", who.ids[p]},
                        {"predicted", who.names[p]}, {"predicted_label", motions[p].label}};
    if (composite) m["composite"] = r.predictions[i];
    if (i < seed_of.size()) m["seed"] = seed_of[i];
    out.push_back(std::move(m));
  }
  return out;
}

// `composite` adds Experiment 2's strict criterion and the chance levels of both.
nlohmann::json ResultJson(const engine::ExperimentResult& r, bool composite) {
  nlohmann::json confusions = nlohmann::json::array();
  for (const engine::Confusion& c : r.confusions) {
    confusions.push_back({{"truth", c.truth}, {"predicted", c.predicted}, {"count", c.count}});
  }
  nlohmann::json per_label = nlohmann::json::array();
  for (const engine::LabelAccuracy& l : r.per_label) {
    per_label.push_back({{"label", l.label},
                         {"queries", l.queries},
                         {"correct", l.correct},
                         {"accuracy", l.accuracy}});
  }
  nlohmann::json out = {{"measure", std::string(engine::MeasureName(r.measure))},
                        {"accuracy", r.accuracy},
                        {"queries", r.queries},
                        {"correct", r.correct},
                        {"pairs", r.pairs},
                        {"us_per_pair", r.us_per_pair},
                        {"confusions", std::move(confusions)},
                        {"per_label", std::move(per_label)}};
  if (composite) {
    out["strict_accuracy"] = r.strict_accuracy;
    out["strict_correct"] = r.strict_correct;
    out["chance_accuracy"] = r.chance_accuracy;
    out["strict_chance_accuracy"] = r.strict_chance_accuracy;
  }
  return out;
}

// The seed of each of `rep`'s pooled answers, in their order.
std::vector<uint64_t> SeedOfAnswers(const engine::RepeatedExperiment& rep) {
  std::vector<uint64_t> out;
  for (size_t i = 0; i < rep.runs.size(); ++i) {
    out.insert(out.end(), rep.runs[i].query_indices.size(), rep.seeds[i]);
  }
  return out;
}

nlohmann::json SpreadJson(const engine::RepeatedExperiment& rep) {
  nlohmann::json per_seed = nlohmann::json::array();
  for (size_t i = 0; i < rep.runs.size(); ++i) {
    per_seed.push_back({{"seed", rep.seeds[i]},
                        {"accuracy", rep.runs[i].accuracy},
                        {"queries", rep.runs[i].queries},
                        {"correct", rep.runs[i].correct},
                        {"strict_accuracy", rep.runs[i].strict_accuracy},
                        {"strict_correct", rep.runs[i].strict_correct}});
  }
  return {{"mean_accuracy", rep.mean_accuracy},
          {"sd_accuracy", rep.sd_accuracy},
          {"min_accuracy", rep.min_accuracy},
          {"max_accuracy", rep.max_accuracy},
          {"per_seed", std::move(per_seed)}};
}

}  // namespace

int RunEval(const EvalOptions& options) {
  Result<std::vector<engine::Measure>> measures = ParseMeasures(options.measures);
  if (!measures.ok()) return Fail(measures.status());
  if (options.experiment != "loo" && options.experiment != "composite") {
    return Fail(
        Status::InvalidArgument("--experiment " + options.experiment, "expected loo or composite"));
  }
  if (options.composites < 1) {
    return Fail(Status::InvalidArgument("--composites " + std::to_string(options.composites),
                                        "expected at least 1"));
  }
  if (options.slide < 0) {
    return Fail(Status::InvalidArgument("--slide " + std::to_string(options.slide),
                                        "expected 0 (subsequence) or a positive slide"));
  }
  if (options.seeds < 1) {
    return Fail(
        Status::InvalidArgument("--seeds " + std::to_string(options.seeds), "expected at least 1"));
  }
  if (options.seeds > 1 && options.experiment != "composite") {
    return Fail(Status::InvalidArgument("--seeds " + std::to_string(options.seeds),
                                        "only Experiment 2 (--experiment composite) draws with "
                                        "seeds; leave-one-out has nothing to repeat"));
  }
  if (options.label.empty()) return Fail(Status::InvalidArgument("--label", "give a label key"));
  Result<engine::PrepareOptions> prepare_options = ToPrepareOptions(options.prepare);
  if (!prepare_options.ok()) return Fail(prepare_options.status());

  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/false);
  if (!archive.ok()) return Fail(archive.status());
  Result<std::vector<MotionInfo>> infos = archive->List();
  if (!infos.ok()) return Fail(infos.status());
  std::set<std::string> keys;
  std::vector<engine::LabelledMotion> motions;
  MotionNames who;
  int skipped = 0;
  for (const MotionInfo& info : *infos) {
    for (const auto& [key, value] : info.labels) keys.insert(key);
    const auto label = info.labels.find(options.label);
    if (label == info.labels.end()) {
      ++skipped;
      continue;
    }
    Result<Motion> motion = archive->Load(info.id);
    if (!motion.ok()) return Fail(motion.status());
    Result<engine::Prepared> prepared = engine::Prepare(*motion, *prepare_options);
    if (!prepared.ok())
      return Fail(prepared.status().WithContext("motion " + std::to_string(info.id)));
    motions.push_back(engine::LabelledMotion{std::move(prepared).value(), label->second});
    who.ids.push_back(info.id);
    who.names.push_back(info.name);
  }
  if (motions.empty()) {
    std::string known;
    for (const std::string& k : keys) known += (known.empty() ? "" : ", ") + k;
    return Fail(Status::InvalidArgument(
        "--label " + options.label,
        "no motion of the archive (" + std::to_string(infos->size()) + " motions) has label '" +
            options.label + "'; label keys present: " + (known.empty() ? "none" : known)));
  }

  engine::ExperimentOptions experiment;
  experiment.threads = options.threads;
  experiment.max_confusions = 5;
  const bool composite = options.experiment == "composite";
  if (options.slide > 0) {
    experiment.partial = {engine::PartialMode::kSlidingWindow, options.slide};
  } else {
    experiment.partial = {engine::PartialMode::kSubsequence, 20};
  }
  const bool repeated = options.seeds > 1;
  std::vector<engine::Composite> composites;
  if (composite && !repeated) {
    Result<std::vector<engine::Composite>> built =
        engine::BuildComposites(motions, options.composites, options.seed);
    if (!built.ok()) return Fail(built.status());
    composites = std::move(built).value();
  }
  std::vector<uint64_t> seed_list;
  for (int i = 0; i < options.seeds; ++i) seed_list.push_back(options.seed + i);

  // Per measure: the result (pooled over the seeds when repeated) and, repeated, every run.
  std::vector<engine::ExperimentResult> results;
  std::vector<engine::RepeatedExperiment> spreads;
  for (engine::Measure measure : *measures) {
    if (repeated) {
      Result<engine::RepeatedExperiment> rep = engine::RepeatedCompositeExperiment(
          measure, motions, options.composites, seed_list, experiment);
      if (!rep.ok()) return Fail(rep.status().WithContext("eval --label " + options.label));
      results.push_back(rep->pooled);
      spreads.push_back(std::move(rep).value());
      continue;
    }
    Result<engine::ExperimentResult> r =
        composite ? engine::CompositeExperiment(measure, motions, composites, experiment)
                  : engine::LeaveOneOut(measure, motions, experiment);
    if (!r.ok()) return Fail(r.status().WithContext("eval --label " + options.label));
    results.push_back(std::move(r).value());
  }

  Status written;
  const std::string configuration = engine::PrepareOptionsKey(*prepare_options);
  if (options.output.json) {
    nlohmann::json list = nlohmann::json::array();
    for (size_t i = 0; i < results.size(); ++i) {
      nlohmann::json m = ResultJson(results[i], composite);
      m["mistakes"] = MistakesJson(results[i], motions, who, composite,
                                   repeated ? SeedOfAnswers(spreads[i]) : std::vector<uint64_t>{});
      if (repeated) m["seeds"] = SpreadJson(spreads[i]);
      list.push_back(std::move(m));
    }
    nlohmann::json out = {{"experiment", options.experiment},
                          {"label", options.label},
                          {"default_measure", std::string(engine::MeasureName(kDefaultMeasure))},
                          {"configuration", configuration},
                          {"motions", motions.size()},
                          {"skipped", skipped},
                          {"measures", std::move(list)}};
    if (composite) {
      out["composites"] = options.composites;
      out["seed"] = options.seed;
      out["seeds"] = options.seeds;
      out["mode"] = options.slide > 0 ? "window" : "subsequence";
      out["slide"] = options.slide;
    }
    written = WriteJson(out, options.output.out);
  } else {
    std::vector<std::string> columns = {"measure", "accuracy_%", "correct/queries", "us/pair",
                                        "top confusions"};
    if (composite) {  // the strict criterion and the chance level of each, after the counts
      columns.insert(columns.begin() + 3, {"strict_%", "chance_%", "strict_chance_%"});
    }
    if (repeated) {  // the pooled accuracy, then its spread over the seeds
      columns.insert(columns.begin() + 2, {"mean_%", "sd", "min-max_%"});
    }
    std::vector<int> right_aligned;  // every column but the measure and the confusions
    for (int c = 1; c + 1 < static_cast<int>(columns.size()); ++c) right_aligned.push_back(c);
    Table table(columns, right_aligned);
    for (size_t i = 0; i < results.size(); ++i) {
      const engine::ExperimentResult& r = results[i];
      std::vector<std::string> row = {
          std::string(engine::MeasureName(r.measure)), FormatNumber(100.0 * r.accuracy, 1),
          std::to_string(r.correct) + "/" + std::to_string(r.queries),
          FormatNumber(r.us_per_pair, 1), ConfusionText(r.confusions, 3)};
      if (composite) {
        row.insert(row.begin() + 3, {FormatNumber(100.0 * r.strict_accuracy, 1),
                                     FormatNumber(100.0 * r.chance_accuracy, 1),
                                     FormatNumber(100.0 * r.strict_chance_accuracy, 1)});
      }
      if (repeated) {
        const engine::RepeatedExperiment& rep = spreads[i];
        row.insert(row.begin() + 2, {FormatNumber(100.0 * rep.mean_accuracy, 1),
                                     FormatNumber(100.0 * rep.sd_accuracy, 1),
                                     FormatNumber(100.0 * rep.min_accuracy, 1) + "-" +
                                         FormatNumber(100.0 * rep.max_accuracy, 1)});
      }
      table.AddRow(row);
    }
    std::string text =
        std::string(composite ? "Experiment 2 (composites)" : "Experiment 1 (leave-one-out 1-NN)") +
        ", label " + options.label + ", " + std::to_string(motions.size()) + " motions";
    if (skipped > 0) text += " (" + std::to_string(skipped) + " without the label skipped)";
    if (composite) {
      text += ", " + std::to_string(options.composites) + " composites, " +
              (repeated ? "seeds " + std::to_string(options.seed) + "-" +
                              std::to_string(options.seed + options.seeds - 1)
                        : "seed " + std::to_string(options.seed)) +
              ", " +
              (options.slide > 0 ? "window slide " + std::to_string(options.slide)
                                 : std::string("subsequence alignment"));
    }
    text += "\nconfiguration: " + configuration + "\n" + table.Render();
    for (const engine::RepeatedExperiment& rep : spreads) {
      text += "\n" + std::string(engine::MeasureName(rep.pooled.measure)) + " per seed:";
      for (const engine::ExperimentResult& run : rep.runs) {
        text += " " + FormatNumber(100.0 * run.accuracy, 1);
      }
    }
    if (!spreads.empty()) text += "\n";
    if (options.mistakes) {
      for (size_t i = 0; i < results.size(); ++i) {
        const engine::ExperimentResult& r = results[i];
        const nlohmann::json list =
            MistakesJson(r, motions, who, composite,
                         repeated ? SeedOfAnswers(spreads[i]) : std::vector<uint64_t>{});
        text += "\n" + std::string(engine::MeasureName(r.measure)) + ": " +
                std::to_string(list.size()) + " wrong\n";
        for (const nlohmann::json& m : list) {
          text += "  " + m["query"].get<std::string>() + " (" + m["truth"].get<std::string>() +
                  ") -> " + m["predicted"].get<std::string>() + " (" +
                  m["predicted_label"].get<std::string>() + ")";
          if (composite) text += " in composite " + std::to_string(m["composite"].get<int>());
          if (m.contains("seed")) text += " of seed " + std::to_string(m["seed"].get<uint64_t>());
          text += "\n";
        }
      }
    }
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
