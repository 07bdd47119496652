// `mocapdb eval DB --label KEY`: the paper's Experiment 1 (leave-one-out nearest neighbour) or
// Experiment 2 (partial matching in composites) on every motion of an archive that has the label,
// prepared with the shared preparation flags, for each measure asked. The experiments themselves
// are engine/evaluation.h; this file loads, prepares and prints (table or JSON).
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "cli/sweep.h"
#include "engine/evaluation.h"
#include "engine/prepare.h"
#include "engine/ranking.h"
#include "engine/scorer.h"
#include "storage/archive.h"
#include "storage/shard_set.h"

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
                            const std::vector<std::string>& labels, const MotionNames& who,
                            bool composite, const std::vector<uint64_t>& seed_of = {}) {
  nlohmann::json out = nlohmann::json::array();
  for (size_t i = 0; i < r.query_indices.size(); ++i) {
    if (r.right[i]) continue;
    const int q = r.query_indices[i];
    const int p = r.predicted_motions[i];
    nlohmann::json m = {{"query_id", who.ids[q]},    {"query", who.names[q]},
                        {"truth", labels[q]},        {"predicted_id", who.ids[p]},
                        {"predicted", who.names[p]}, {"predicted_label", labels[p]}};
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
    out["mean_overlap_frames"] = r.mean_overlap_frames;
    out["mean_overlap_fraction"] = r.mean_overlap_fraction;
    // 95 % bootstrap intervals over the queries (issue 21).
    const auto interval = [](const engine::Interval& i) {
      return nlohmann::json{{"lower", i.lower}, {"upper", i.upper}};
    };
    out["intervals"] = {{"accuracy", interval(r.accuracy_interval)},
                        {"strict_accuracy", interval(r.strict_interval)},
                        {"mean_overlap_frames", interval(r.overlap_frames_interval)},
                        {"mean_overlap_fraction", interval(r.overlap_fraction_interval)}};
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
                        {"strict_correct", rep.runs[i].strict_correct},
                        {"mean_overlap_frames", rep.runs[i].mean_overlap_frames},
                        {"mean_overlap_fraction", rep.runs[i].mean_overlap_fraction}});
  }
  return {{"mean_accuracy", rep.mean_accuracy},
          {"sd_accuracy", rep.sd_accuracy},
          {"min_accuracy", rep.min_accuracy},
          {"max_accuracy", rep.max_accuracy},
          {"per_seed", std::move(per_seed)}};
}

// The ranked-list figures of `s` (engine/ranking.h): per measure its mean, interval and chance
// level, and per label its means and chance levels.
nlohmann::json RankingJson(const engine::RankingSummary& s, const engine::BootstrapOptions& b) {
  nlohmann::json out = {{"queries", s.queries},
                        {"resamples", b.resamples},
                        {"bootstrap_seed", b.seed},
                        {"level", b.level}};
  for (int m = 0; m < engine::kRankingMeasures; ++m) {
    out[std::string(engine::RankingMeasureKey(m))] = {{"value", s.mean[m]},
                                                      {"lower", s.interval[m].lower},
                                                      {"upper", s.interval[m].upper},
                                                      {"chance", s.chance[m]}};
  }
  nlohmann::json per_label = nlohmann::json::array();
  for (const engine::LabelRanking& l : s.per_label) {
    nlohmann::json e = {
        {"label", l.label}, {"queries", l.queries}, {"mean_relevant", l.mean_relevant}};
    for (int m = 0; m < engine::kRankingMeasures; ++m) {
      e[std::string(engine::RankingMeasureKey(m))] = {{"value", l.mean.values[m]},
                                                      {"chance", l.chance.values[m]}};
    }
    per_label.push_back(std::move(e));
  }
  out["per_label"] = std::move(per_label);
  return out;
}

// "62.1 (58.0-66.2)": a fraction as a percentage with its interval.
std::string WithInterval(double value, const engine::Interval& i) {
  return FormatNumber(100.0 * value, 1) + " (" + FormatNumber(100.0 * i.lower, 1) + "-" +
         FormatNumber(100.0 * i.upper, 1) + ")";
}

// The ranked-list table of `results` (Experiment 1): one row per measure, then the chance row.
std::string RankingTable(const std::vector<engine::ExperimentResult>& results,
                         const std::vector<std::string>& row_names) {
  const bool named = !row_names.empty();  // a configuration column first
  std::vector<std::string> columns;
  if (named) columns.push_back("configuration");
  columns.push_back("measure");
  std::vector<int> right_aligned;
  for (int m = 0; m < engine::kRankingMeasures; ++m) {
    right_aligned.push_back(static_cast<int>(columns.size()));
    columns.push_back(std::string(engine::RankingMeasureTitle(m)) + "_%");
  }
  Table table(columns, right_aligned);
  for (size_t i = 0; i < results.size(); ++i) {
    const engine::RankingSummary& s = results[i].ranking;
    std::vector<std::string> row;
    if (named) row.push_back(row_names[i]);
    row.push_back(std::string(engine::MeasureName(results[i].measure)));
    for (int m = 0; m < engine::kRankingMeasures; ++m) {
      row.push_back(WithInterval(s.mean[m], s.interval[m]));
    }
    table.AddRow(row);
  }
  if (!results.empty()) {  // the chance levels depend on the labels only: one row
    std::vector<std::string> row;
    if (named) row.push_back("");
    row.push_back("chance");
    for (int m = 0; m < engine::kRankingMeasures; ++m) {
      row.push_back(FormatNumber(100.0 * results[0].ranking.chance[m], 1));
    }
    table.AddRow(row);
  }
  return table.Render();
}

// Per label: queries, mean relevant, chance mAP / P@10 and each measure's mAP / P@10.
std::string PerLabelTable(const std::vector<engine::ExperimentResult>& results) {
  std::vector<std::string> columns = {"label", "queries", "relevant", "chance mAP/P@10_%"};
  for (const engine::ExperimentResult& r : results) {
    columns.push_back(std::string(engine::MeasureName(r.measure)) + " mAP/P@10_%");
  }
  std::vector<int> right_aligned;
  for (int c = 1; c < static_cast<int>(columns.size()); ++c) right_aligned.push_back(c);
  Table table(columns, right_aligned);
  const auto pair = [](const engine::QueryRanking& q) {
    return FormatNumber(100.0 * q.values[engine::kAveragePrecision], 1) + " / " +
           FormatNumber(100.0 * q.values[engine::kPrecisionAt10], 1);
  };
  for (size_t l = 0; l < results[0].ranking.per_label.size(); ++l) {
    const engine::LabelRanking& first = results[0].ranking.per_label[l];
    std::vector<std::string> row = {first.label, std::to_string(first.queries),
                                    FormatNumber(first.mean_relevant, 1), pair(first.chance)};
    for (const engine::ExperimentResult& r : results)
      row.push_back(pair(r.ranking.per_label[l].mean));
    table.AddRow(row);
  }
  return table.Render();
}

// One configuration of a run: its name ("" without --sweep), its entry and its options.
struct Configuration {
  std::string name;
  std::string json;  // the sweep entry as written; "" without --sweep
  engine::PrepareOptions options;
};

// The results of one configuration: per measure, and the spreads of repeated composites.
struct ConfigurationRun {
  std::vector<engine::ExperimentResult> results;
  std::vector<engine::RepeatedExperiment> spreads;
};

nlohmann::json MeasuresJson(const ConfigurationRun& run, const std::vector<std::string>& labels,
                            const MotionNames& who, bool composite, bool repeated,
                            const engine::BootstrapOptions& bootstrap) {
  nlohmann::json list = nlohmann::json::array();
  for (size_t i = 0; i < run.results.size(); ++i) {
    const engine::ExperimentResult& r = run.results[i];
    nlohmann::json m = ResultJson(r, composite);
    if (!composite) m["ranking"] = RankingJson(r.ranking, bootstrap);
    m["mistakes"] =
        MistakesJson(r, labels, who, composite,
                     repeated ? SeedOfAnswers(run.spreads[i]) : std::vector<uint64_t>{});
    if (repeated) m["seeds"] = SpreadJson(run.spreads[i]);
    list.push_back(std::move(m));
  }
  return list;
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
  if (options.resamples < 1) {
    return Fail(Status::InvalidArgument("--resamples " + std::to_string(options.resamples),
                                        "expected at least 1"));
  }
  const bool composite = options.experiment == "composite";
  const bool folded = !options.folds.empty();
  if (folded && composite) {
    return Fail(Status::InvalidArgument("--folds " + options.folds,
                                        "the folds choose by mAP, which only Experiment 1 "
                                        "(--experiment loo) ranks"));
  }
  if (options.fold_count < 0 || (options.fold_count != 0 && !folded)) {
    return Fail(Status::InvalidArgument(
        "--fold-count " + std::to_string(options.fold_count),
        folded ? "expected 0 (one fold per value) or at least 2" : "give --folds KEY too"));
  }
  if (options.label.empty()) return Fail(Status::InvalidArgument("--label", "give a label key"));
  // The configurations: every entry of --sweep, or the preparation flags alone.
  std::vector<Configuration> configurations;
  const bool swept = !options.sweep.empty();
  if (swept) {
    Result<std::vector<SweepEntry>> entries = ReadSweepFile(options.sweep, options.prepare);
    if (!entries.ok()) return Fail(entries.status().WithContext("--sweep"));
    for (SweepEntry& e : *entries) {
      configurations.push_back(Configuration{e.name, e.json, std::move(e.options)});
    }
  } else {
    Result<engine::PrepareOptions> prepare_options = ToPrepareOptions(options.prepare);
    if (!prepare_options.ok()) return Fail(prepare_options.status());
    configurations.push_back(Configuration{"", "", std::move(prepare_options).value()});
  }

  // An archive's motions by id, or a shard list's (ListShardedMotions: every shard's, loaded).
  const bool sharded = storage::IsShardSetLocation(options.archive);
  std::optional<Archive> archive;
  std::vector<Motion> sharded_motions;  // a shard list's, in the order of infos
  Result<std::vector<MotionInfo>> infos = std::vector<MotionInfo>{};
  if (sharded) {
    infos = storage::ListShardedMotions(options.archive, &sharded_motions);
  } else {
    Result<Archive> opened = OpenArchiveForCommand(options.archive, /*writable=*/false);
    if (!opened.ok()) return Fail(opened.status());
    archive.emplace(std::move(opened).value());
    infos = archive->List();
  }
  if (!infos.ok()) return Fail(infos.status());
  std::set<std::string> keys;
  std::vector<Motion> parsed;  // parsed once, prepared per configuration
  std::vector<std::string> labels, fold_values;
  MotionNames who;
  int skipped = 0;
  for (size_t at = 0; at < infos->size(); ++at) {
    const MotionInfo& info = (*infos)[at];
    for (const auto& [key, value] : info.labels) keys.insert(key);
    const auto label = info.labels.find(options.label);
    if (label == info.labels.end()) {
      ++skipped;
      continue;
    }
    if (folded) {
      const auto fold = info.labels.find(options.folds);
      if (fold == info.labels.end()) {
        return Fail(Status::InvalidArgument("--folds " + options.folds,
                                            "motion " + std::to_string(info.id) + " (" + info.name +
                                                ") has label '" + options.label + "' but not '" +
                                                options.folds + "'"));
      }
      fold_values.push_back(fold->second);
    }
    Result<Motion> motion =
        sharded ? Result<Motion>(std::move(sharded_motions[at])) : archive->Load(info.id);
    if (!motion.ok()) return Fail(motion.status());
    parsed.push_back(std::move(motion).value());
    labels.push_back(label->second);
    who.ids.push_back(info.id);
    who.names.push_back(info.name);
  }
  if (parsed.empty()) {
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
  experiment.bootstrap.resamples = options.resamples;
  experiment.bootstrap.seed = options.bootstrap_seed;
  experiment.keep_scores = folded;
  if (options.slide > 0) {
    experiment.partial = {engine::PartialMode::kSlidingWindow, options.slide};
  } else {
    experiment.partial = {engine::PartialMode::kSubsequence, 20};
  }
  const bool repeated = options.seeds > 1;
  std::vector<uint64_t> seed_list;
  for (int i = 0; i < options.seeds; ++i) seed_list.push_back(options.seed + i);

  // Per configuration: prepare every parsed motion, then each measure's experiment.
  std::vector<ConfigurationRun> runs;
  for (const Configuration& config : configurations) {
    const std::string context =
        config.name.empty() ? "eval --label " + options.label : "configuration " + config.name;
    std::vector<engine::LabelledMotion> motions;
    for (size_t i = 0; i < parsed.size(); ++i) {
      Result<engine::Prepared> prepared = engine::Prepare(parsed[i], config.options);
      if (!prepared.ok()) {
        Status s = prepared.status().WithContext("motion " + std::to_string(who.ids[i]));
        return Fail(config.name.empty() ? s : s.WithContext(context));
      }
      motions.push_back(engine::LabelledMotion{std::move(prepared).value(), labels[i]});
    }
    std::vector<engine::Composite> composites;
    if (composite && !repeated) {
      Result<std::vector<engine::Composite>> built =
          engine::BuildComposites(motions, options.composites, options.seed);
      if (!built.ok()) return Fail(built.status());
      composites = std::move(built).value();
    }
    ConfigurationRun run;
    for (engine::Measure measure : *measures) {
      if (repeated) {
        Result<engine::RepeatedExperiment> rep = engine::RepeatedCompositeExperiment(
            measure, motions, options.composites, seed_list, experiment);
        if (!rep.ok()) return Fail(rep.status().WithContext(context));
        run.results.push_back(rep->pooled);
        run.spreads.push_back(std::move(rep).value());
        continue;
      }
      Result<engine::ExperimentResult> r =
          composite ? engine::CompositeExperiment(measure, motions, composites, experiment)
                    : engine::LeaveOneOut(measure, motions, experiment);
      if (!r.ok()) return Fail(r.status().WithContext(context));
      run.results.push_back(std::move(r).value());
    }
    runs.push_back(std::move(run));
  }

  // --folds: per measure, the protocol of engine/ranking.h over the configurations.
  std::vector<engine::CrossValidation> folds;
  if (folded) {
    for (size_t m = 0; m < measures->size(); ++m) {
      std::vector<const engine::ScoreTable*> tables;
      for (const ConfigurationRun& run : runs) tables.push_back(&run.results[m].scores);
      Result<engine::CrossValidation> cv = engine::CrossValidate(
          labels, fold_values, options.fold_count, tables, experiment.bootstrap);
      if (!cv.ok()) return Fail(cv.status().WithContext("--folds " + options.folds));
      folds.push_back(std::move(cv).value());
    }
  }
  const auto config_name = [&](size_t c) {
    return configurations[c].name.empty() ? std::string("flags") : configurations[c].name;
  };

  Status written;
  if (options.output.json) {
    nlohmann::json out = {{"experiment", options.experiment},
                          {"label", options.label},
                          {"default_measure", std::string(engine::MeasureName(kDefaultMeasure))},
                          {"motions", parsed.size()},
                          {"skipped", skipped}};
    if (swept) {
      out["sweep"] = options.sweep;
      nlohmann::json list = nlohmann::json::array();
      for (size_t c = 0; c < configurations.size(); ++c) {
        list.push_back({{"name", configurations[c].name},
                        {"options", nlohmann::json::parse(configurations[c].json)},
                        {"configuration", engine::PrepareOptionsKey(configurations[c].options)},
                        {"measures", MeasuresJson(runs[c], labels, who, composite, repeated,
                                                  experiment.bootstrap)}});
      }
      out["configurations"] = std::move(list);
    } else {
      out["configuration"] = engine::PrepareOptionsKey(configurations[0].options);
      out["measures"] =
          MeasuresJson(runs[0], labels, who, composite, repeated, experiment.bootstrap);
    }
    if (composite) {
      out["composites"] = options.composites;
      out["seed"] = options.seed;
      out["seeds"] = options.seeds;
      out["mode"] = options.slide > 0 ? "window" : "subsequence";
      out["slide"] = options.slide;
    }
    if (folded) {
      nlohmann::json per_measure = nlohmann::json::array();
      for (size_t m = 0; m < folds.size(); ++m) {
        nlohmann::json per_fold = nlohmann::json::array();
        for (size_t f = 0; f < folds[m].folds.size(); ++f) {
          const engine::FoldChoice& choice = folds[m].folds[f];
          nlohmann::json tried = nlohmann::json::array();
          for (size_t c = 0; c < configurations.size(); ++c) {
            tried.push_back({{"name", config_name(c)},
                             {"train_map", choice.train_map[c]},
                             {"train_queries", choice.train_queries[c]},
                             {"held_out_map", choice.held_out_map[c]}});
          }
          per_fold.push_back({{"fold", f},
                              {"values", choice.values},
                              {"chosen", config_name(choice.chosen)},
                              {"held_out_queries", choice.held_out_queries},
                              {"configurations", std::move(tried)}});
        }
        per_measure.push_back({{"measure", std::string(engine::MeasureName((*measures)[m]))},
                               {"per_fold", std::move(per_fold)},
                               {"held_out", RankingJson(folds[m].summary, experiment.bootstrap)}});
      }
      out["folds"] = {{"key", options.folds},
                      {"fold_count", options.fold_count},
                      {"folds", folds.empty() ? 0 : folds[0].folds.size()},
                      {"per_measure", std::move(per_measure)}};
    }
    written = WriteJson(out, options.output.out);
  } else {
    std::string text =
        std::string(composite ? "Experiment 2 (composites)" : "Experiment 1 (leave-one-out 1-NN)") +
        ", label " + options.label + ", " + std::to_string(parsed.size()) + " motions";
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
    const std::string bootstrap_text = "95 % percentile bootstrap over the queries, " +
                                       std::to_string(options.resamples) + " resamples, seed " +
                                       std::to_string(options.bootstrap_seed);
    if (swept) {
      // One row per configuration and measure.
      text += ", " + std::to_string(configurations.size()) + " configurations of " + options.sweep +
              "\n";
      std::vector<engine::ExperimentResult> rows;
      std::vector<std::string> names;
      for (size_t c = 0; c < configurations.size(); ++c) {
        for (const engine::ExperimentResult& r : runs[c].results) {
          rows.push_back(r);
          names.push_back(configurations[c].name);
        }
      }
      std::vector<std::string> columns = {"configuration", "measure", "accuracy_%",
                                          "correct/queries"};
      if (composite) columns.insert(columns.end(), {"strict_%", "overlap_frames", "overlap_%"});
      std::vector<int> right_aligned;
      for (int c = 2; c < static_cast<int>(columns.size()); ++c) right_aligned.push_back(c);
      Table table(columns, right_aligned);
      for (size_t i = 0; i < rows.size(); ++i) {
        const engine::ExperimentResult& r = rows[i];
        std::vector<std::string> row = {
            names[i], std::string(engine::MeasureName(r.measure)),
            FormatNumber(100.0 * r.accuracy, 1),
            std::to_string(r.correct) + "/" + std::to_string(r.queries)};
        if (composite) {
          row.insert(row.end(), {FormatNumber(100.0 * r.strict_accuracy, 1),
                                 FormatNumber(r.mean_overlap_frames, 1),
                                 FormatNumber(100.0 * r.mean_overlap_fraction, 1)});
        }
        table.AddRow(row);
      }
      text += table.Render();
      if (!composite) {
        text += "\nranked lists (%, " + bootstrap_text + "):\n" + RankingTable(rows, names);
      }
      text += "\n";
      for (const Configuration& config : configurations) {
        text += config.name + ": " + config.json + "\n  " +
                engine::PrepareOptionsKey(config.options) + "\n";
      }
    } else {
      const std::vector<engine::ExperimentResult>& results = runs[0].results;
      const std::vector<engine::RepeatedExperiment>& spreads = runs[0].spreads;
      std::vector<std::string> columns = {"measure", "accuracy_%", "correct/queries", "us/pair",
                                          "top confusions"};
      if (composite) {  // the strict criterion, the chance levels and the overlap
        columns.insert(columns.begin() + 3,
                       {"strict_%", "chance_%", "strict_chance_%", "overlap_frames", "overlap_%"});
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
                                       FormatNumber(100.0 * r.strict_chance_accuracy, 1),
                                       FormatNumber(r.mean_overlap_frames, 1),
                                       FormatNumber(100.0 * r.mean_overlap_fraction, 1)});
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
      text += "\nconfiguration: " + engine::PrepareOptionsKey(configurations[0].options) + "\n" +
              table.Render();
      if (!composite) {
        text += "\nranked lists (%, " + bootstrap_text + "):\n" + RankingTable(results, {}) +
                "\nper label (mAP / P@10, %):\n" + PerLabelTable(results);
      } else {
        Table intervals({"measure", "accuracy_%", "strict_%", "overlap_frames", "overlap_%"},
                        {1, 2, 3, 4});
        for (const engine::ExperimentResult& r : results) {
          intervals.AddRow({std::string(engine::MeasureName(r.measure)),
                            WithInterval(r.accuracy, r.accuracy_interval),
                            WithInterval(r.strict_accuracy, r.strict_interval),
                            FormatNumber(r.mean_overlap_frames, 1) + " (" +
                                FormatNumber(r.overlap_frames_interval.lower, 1) + "-" +
                                FormatNumber(r.overlap_frames_interval.upper, 1) + ")",
                            WithInterval(r.mean_overlap_fraction, r.overlap_fraction_interval)});
        }
        text += "\nintervals (" + bootstrap_text + "):\n" + intervals.Render();
      }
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
              MistakesJson(r, labels, who, composite,
                           repeated ? SeedOfAnswers(spreads[i]) : std::vector<uint64_t>{});
          text += "\n" + std::string(engine::MeasureName(r.measure)) + ": " +
                  std::to_string(list.size()) + " wrong\n";
          for (const nlohmann::json& m : list) {
            text += "  " + m["query"].get<std::string>() + " (" + m["truth"].get<std::string>() +
                    ") -> " + m["predicted"].get<std::string>() + " (" +
                    m["predicted_label"].get<std::string>() + ")";
            if (composite) text += " in composite " + std::to_string(m["composite"].get<int>());
            if (m.contains("seed")) {
              text += " of seed " + std::to_string(m["seed"].get<uint64_t>());
            }
            text += "\n";
          }
        }
      }
    }
    for (size_t m = 0; m < folds.size(); ++m) {
      const engine::CrossValidation& cv = folds[m];
      text += "\nfolds of " + options.folds + " (" + std::to_string(cv.folds.size()) +
              (options.fold_count == 0 ? " folds, one per value" : " folds") + "), " +
              std::string(engine::MeasureName((*measures)[m])) +
              ": each fold's configuration chosen by mAP on the other folds (train), reported "
              "on the fold (held out)\n";
      std::vector<std::string> columns = {"fold", "values", "queries", "chosen"};
      for (size_t c = 0; c < configurations.size(); ++c) {
        columns.push_back(config_name(c) + " train/held_%");
      }
      std::vector<int> right_aligned = {0, 2};
      for (size_t c = 0; c < configurations.size(); ++c) {
        right_aligned.push_back(static_cast<int>(4 + c));
      }
      Table table(columns, right_aligned);
      for (size_t f = 0; f < cv.folds.size(); ++f) {
        const engine::FoldChoice& choice = cv.folds[f];
        std::string values;
        for (const std::string& v : choice.values) values += (values.empty() ? "" : ",") + v;
        std::vector<std::string> row = {std::to_string(f), values,
                                        std::to_string(choice.held_out_queries),
                                        config_name(choice.chosen)};
        for (size_t c = 0; c < configurations.size(); ++c) {
          row.push_back(FormatNumber(100.0 * choice.train_map[c], 1) + " / " +
                        FormatNumber(100.0 * choice.held_out_map[c], 1));
        }
        table.AddRow(row);
      }
      text += table.Render();
      const engine::RankingSummary& s = cv.summary;
      text += "held out, pooled over the folds (" + std::to_string(s.queries) + " queries; " +
              bootstrap_text + "):";
      for (int k = 0; k < engine::kRankingMeasures; ++k) {
        text += (k == 0 ? " " : ", ") + std::string(engine::RankingMeasureTitle(k)) + " " +
                WithInterval(s.mean[k], s.interval[k]);
      }
      text += "\n";
    }
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
