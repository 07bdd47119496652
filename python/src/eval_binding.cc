// Archive.eval(label, ...): the paper's experiments as `mocapdb eval` runs them
// (engine/evaluation.h): every motion with label `label`, prepared with the preset or key (not
// the archive's configuration: as the CLI's preparation flags), Experiment 1 ("loo",
// leave-one-out 1-NN) or 2 ("composite"), per measure. Returns the `mocapdb eval --json` fields
// experiment, label, configuration, motions, skipped, measures (measure, accuracy, queries,
// correct, pairs, us_per_pair, confusions, per_label; composite adds strict_accuracy,
// strict_correct, chance_accuracy, strict_chance_accuracy) and for composites composites, seed,
// mode, slide; Experiment 1 adds per measure `ranking` (mAP, P@k and R@k for k = 1, 5, 10,
// NDCG@10, each {value, lower, upper, chance}, the 95 % bootstrap interval over queries seeded
// with bootstrap_seed, and per_label). Not here: --seeds repetitions and --mistakes.
#include <pybind11/stl.h>

#include <set>

#include "engine/evaluation.h"
#include "engine/scorer.h"
#include "python/src/archive_handle.h"
#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "python/src/prepare_options.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

struct EvalRequest {
  std::string label;
  bool composite = false;
  std::vector<engine::Measure> measures;
  engine::PrepareOptions prepare;
  int composites = 30;
  uint64_t seed = 1;
  int slide = 20;
  engine::BootstrapOptions bootstrap;
};

struct EvalAnswer {
  std::vector<engine::ExperimentResult> results;
  size_t motions = 0;
  int skipped = 0;
};

EvalAnswer Evaluate(ArchiveHandle& h, const EvalRequest& r) {
  Archive& archive = h.archive();
  std::vector<engine::LabelledMotion> motions;
  std::set<std::string> keys;
  EvalAnswer a;
  const std::vector<MotionInfo> infos = ValueOrThrow(archive.List());
  for (const MotionInfo& info : infos) {
    for (const auto& [key, value] : info.labels) keys.insert(key);
    const auto label = info.labels.find(r.label);
    if (label == info.labels.end()) {
      ++a.skipped;
      continue;
    }
    Motion motion = ValueOrThrow(archive.Load(info.id));
    Result<engine::Prepared> prepared = engine::Prepare(motion, r.prepare);
    if (!prepared.ok()) {
      throw StatusError(prepared.status().WithContext("motion " + std::to_string(info.id)));
    }
    motions.push_back({std::move(prepared).value(), label->second});
  }
  if (motions.empty()) {
    std::string known;
    for (const std::string& k : keys) known += (known.empty() ? "" : ", ") + k;
    ThrowInvalid("eval(): label " + r.label,
                 "no motion of the archive (" + std::to_string(infos.size()) +
                     " motions) has label '" + r.label +
                     "'; label keys present: " + (known.empty() ? "none" : known));
  }
  engine::ExperimentOptions experiment;
  experiment.max_confusions = 5;
  experiment.bootstrap = r.bootstrap;
  experiment.partial = r.slide > 0
                           ? engine::PartialOptions{engine::PartialMode::kSlidingWindow, r.slide}
                           : engine::PartialOptions{engine::PartialMode::kSubsequence, 20};
  std::vector<engine::Composite> composites;
  if (r.composite) {
    composites = ValueOrThrow(engine::BuildComposites(motions, r.composites, r.seed));
  }
  for (engine::Measure measure : r.measures) {
    Result<engine::ExperimentResult> result =
        r.composite ? engine::CompositeExperiment(measure, motions, composites, experiment)
                    : engine::LeaveOneOut(measure, motions, experiment);
    if (!result.ok()) throw StatusError(result.status().WithContext("eval(" + r.label + ")"));
    a.results.push_back(std::move(result).value());
  }
  a.motions = motions.size();
  return a;
}

// Experiment 1's ranked-list figures (engine/ranking.h), as `mocapdb eval --json` gives them.
py::dict RankingDict(const engine::RankingSummary& s, const engine::BootstrapOptions& b) {
  py::dict out;
  out["queries"] = s.queries;
  out["resamples"] = b.resamples;
  out["bootstrap_seed"] = b.seed;
  out["level"] = b.level;
  for (int m = 0; m < engine::kRankingMeasures; ++m) {
    py::dict d;
    d["value"] = s.mean[m];
    d["lower"] = s.interval[m].lower;
    d["upper"] = s.interval[m].upper;
    d["chance"] = s.chance[m];
    out[py::str(std::string(engine::RankingMeasureKey(m)))] = d;
  }
  py::list per_label;
  for (const engine::LabelRanking& l : s.per_label) {
    py::dict e;
    e["label"] = l.label;
    e["queries"] = l.queries;
    e["mean_relevant"] = l.mean_relevant;
    for (int m = 0; m < engine::kRankingMeasures; ++m) {
      py::dict d;
      d["value"] = l.mean.values[m];
      d["chance"] = l.chance.values[m];
      e[py::str(std::string(engine::RankingMeasureKey(m)))] = d;
    }
    per_label.append(e);
  }
  out["per_label"] = per_label;
  return out;
}

py::dict ResultDict(const engine::ExperimentResult& r, bool composite,
                    const engine::BootstrapOptions& bootstrap) {
  py::list confusions;
  for (const engine::Confusion& c : r.confusions) {
    py::dict d;
    d["truth"] = c.truth;
    d["predicted"] = c.predicted;
    d["count"] = c.count;
    confusions.append(d);
  }
  py::list per_label;
  for (const engine::LabelAccuracy& l : r.per_label) {
    py::dict d;
    d["label"] = l.label;
    d["queries"] = l.queries;
    d["correct"] = l.correct;
    d["accuracy"] = l.accuracy;
    per_label.append(d);
  }
  py::dict out;
  out["measure"] = std::string(engine::MeasureName(r.measure));
  out["accuracy"] = r.accuracy;
  out["queries"] = r.queries;
  out["correct"] = r.correct;
  out["pairs"] = r.pairs;
  out["us_per_pair"] = r.us_per_pair;
  out["confusions"] = confusions;
  out["per_label"] = per_label;
  if (composite) {
    out["strict_accuracy"] = r.strict_accuracy;
    out["strict_correct"] = r.strict_correct;
    out["chance_accuracy"] = r.chance_accuracy;
    out["strict_chance_accuracy"] = r.strict_chance_accuracy;
  } else {
    out["ranking"] = RankingDict(r.ranking, bootstrap);
  }
  return out;
}

}  // namespace

void AddEvalMethods(ArchiveClass& c) {
  c.def(
      "eval",
      [](const std::shared_ptr<ArchiveHandle>& h, const std::string& label,
         const std::string& experiment, const std::vector<std::string>& measures,
         const std::string& preset, std::optional<std::string> key, int composites, uint64_t seed,
         int slide, uint64_t bootstrap_seed) {
        EvalRequest r;
        r.label = label;
        if (label.empty()) ThrowInvalid("eval(): label", "give a label key");
        if (experiment != "loo" && experiment != "composite") {
          ThrowInvalid("eval(): experiment \"" + experiment + "\"", "expected loo or composite");
        }
        r.composite = experiment == "composite";
        for (const std::string& name : measures) {
          Result<engine::Measure> m = engine::ParseMeasure(name);
          if (!m.ok()) throw StatusError(m.status().WithContext("eval(): measures"));
          r.measures.push_back(*m);
        }
        if (r.measures.empty()) ThrowInvalid("eval(): measures", "expected altk, dtw or amss");
        if (composites < 1) ThrowInvalid("eval(): composites", "expected at least 1");
        if (slide < 0) ThrowInvalid("eval(): slide", "expected 0 (subsequence) or more");
        r.prepare = PrepareOptionsFrom("eval()", preset, key);
        r.composites = composites;
        r.seed = seed;
        r.slide = slide;
        r.bootstrap.seed = bootstrap_seed;
        EvalAnswer a = RunInterruptible([h, r] {
          std::lock_guard<std::mutex> lock(h->mutex());
          return Evaluate(*h, r);
        });
        py::list list;
        for (const auto& result : a.results)
          list.append(ResultDict(result, r.composite, r.bootstrap));
        py::dict out;
        out["experiment"] = experiment;
        out["label"] = label;
        out["configuration"] = engine::PrepareOptionsKey(r.prepare);
        out["motions"] = a.motions;
        out["skipped"] = a.skipped;
        out["measures"] = list;
        if (r.composite) {
          out["composites"] = composites;
          out["seed"] = seed;
          out["mode"] = slide > 0 ? "window" : "subsequence";
          out["slide"] = slide;
        }
        return out;
      },
      py::arg("label"), py::arg("experiment") = "loo",
      py::arg("measures") = std::vector<std::string>{"altk", "dtw", "amss"},
      py::arg("preset") = "default", py::arg("key") = py::none(), py::arg("composites") = 30,
      py::arg("seed") = 1, py::arg("slide") = 20, py::arg("bootstrap_seed") = 1);
}

}  // namespace mocapdb::python
