// `mocapdb compare A B`: prepares two clips with the shared preparation flags and scores them
// with each requested measure, whole or partial (the best segment of the longer clip).
#include <chrono>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_source.h"
#include "cli/output.h"
#include "engine/partial.h"
#include "engine/prepare.h"
#include "engine/scorer.h"

namespace mocapdb::cli {
namespace {

nlohmann::json ClipJson(const Clip& clip, const engine::Prepared& prepared) {
  return {{"name", clip.motion.name},          {"source", clip.motion.source},
          {"frames", clip.motion.frame_count}, {"first_frame", clip.first_frame},
          {"fps", clip.motion.frame_rate_hz},  {"keypoints", prepared.features.length()},
          {"dims", prepared.poses.dims()}};
}

}  // namespace

int RunCompare(const CompareOptions& options) {
  std::vector<engine::Measure> measures;
  if (options.measure == "all") {
    measures = {engine::Measure::kAltk, engine::Measure::kDtw, engine::Measure::kAmss};
  } else {
    Result<engine::Measure> m = engine::ParseMeasure(options.measure);
    if (!m.ok()) return Fail(m.status().WithContext("--measure"));
    measures = {*m};
  }
  if (options.slide < 0) {
    return Fail(Status::InvalidArgument("--slide " + std::to_string(options.slide),
                                        "expected a positive number of frames"));
  }
  Result<engine::PrepareOptions> prepare_options = ToPrepareOptions(options.prepare);
  if (!prepare_options.ok()) return Fail(prepare_options.status());

  Result<Clip> a = LoadClip(options.a, options.archive, options.frames_a);
  if (!a.ok()) return Fail(a.status());
  Result<Clip> b = LoadClip(options.b, options.archive, options.frames_b);
  if (!b.ok()) return Fail(b.status());
  Result<engine::Prepared> pa = engine::Prepare(a->motion, *prepare_options);
  if (!pa.ok()) return Fail(pa.status().WithContext(a->motion.source));
  Result<engine::Prepared> pb = engine::Prepare(b->motion, *prepare_options);
  if (!pb.ok()) return Fail(pb.status().WithContext(b->motion.source));
  if (pa->poses.dims() != pb->poses.dims()) {
    return Fail(Status::InvalidArgument(
        "compare", "the clips have different joint sets (" + std::to_string(pa->poses.dims() / 3) +
                       " and " + std::to_string(pb->poses.dims() / 3) +
                       " joints selected): choose common joints with --joints"));
  }

  // In partial mode the shorter clip is the query and the longer one is searched.
  const bool a_is_query = a->motion.frame_count <= b->motion.frame_count;
  const Clip& searched_clip = a_is_query ? *b : *a;
  const engine::Prepared& query = a_is_query ? *pa : *pb;
  const engine::Prepared& searched = a_is_query ? *pb : *pa;

  engine::ScoreOptions score_options;
  score_options.want_path = options.path;
  nlohmann::json results = nlohmann::json::array();
  Table table({"measure", "score", "raw_score", "path_cells", "segment", "us"}, {1, 2, 3, 5});
  for (engine::Measure measure : measures) {
    const auto start = std::chrono::steady_clock::now();
    engine::MatchScore score;
    if (options.partial) {
      engine::PartialOptions partial;
      partial.mode = options.slide > 0 ? engine::PartialMode::kSlidingWindow
                                       : engine::PartialMode::kSubsequence;
      if (options.slide > 0) partial.slide = options.slide;
      Result<engine::MatchScore> r =
          engine::PartialMatch(measure, engine::SequenceFor(query, measure),
                               engine::SequenceFor(searched, measure), partial, score_options);
      if (!r.ok()) return Fail(r.status());
      score = std::move(r).value();
    } else {
      score = engine::ScoreSequences(measure, engine::SequenceFor(*pa, measure),
                                     engine::SequenceFor(*pb, measure), score_options);
    }
    const double us =
        std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - start).count();
    nlohmann::json r = {{"measure", std::string(engine::MeasureName(measure))},
                        {"score", score.score},
                        {"raw_score", score.raw_score},
                        {"path_cells", score.path_cells},
                        {"us", us}};
    std::string segment = "-";
    if (options.partial) {
      const int offset = searched_clip.first_frame;
      r["start_frame"] = score.start_frame + offset;
      r["end_frame"] = score.end_frame + offset;
      r["searched"] = a_is_query ? "b" : "a";
      r["mode"] = options.slide > 0 ? "window" : "subsequence";
      segment = std::to_string(score.start_frame + offset) + ":" +
                std::to_string(score.end_frame + offset);
    }
    if (options.path) {
      // Pairs of (a frame, b frame) in the clips' original frame numbers.
      nlohmann::json path = nlohmann::json::array();
      const bool swapped = options.partial && !a_is_query;
      const int off_first = (swapped ? b : a)->first_frame;
      const int off_second = (swapped ? a : b)->first_frame;
      for (const auto& [i, j] : score.path) {
        if (swapped) {
          path.push_back({j + off_second, i + off_first});
        } else {
          path.push_back({i + off_first, j + off_second});
        }
      }
      r["path"] = std::move(path);
    }
    results.push_back(std::move(r));
    table.AddRow({std::string(engine::MeasureName(measure)), FormatNumber(score.score, 4),
                  FormatNumber(score.raw_score, 3), std::to_string(score.path_cells), segment,
                  FormatNumber(us, 0)});
  }

  Status written;
  if (options.output.json) {
    nlohmann::json out = {{"a", ClipJson(*a, *pa)},
                          {"b", ClipJson(*b, *pb)},
                          {"configuration", engine::PrepareOptionsKey(*prepare_options)},
                          {"partial", options.partial},
                          {"results", std::move(results)}};
    written = WriteJson(out, options.output.out);
  } else {
    std::string text = "a: " + a->motion.name + " (" + std::to_string(a->motion.frame_count) +
                       " frames, " + std::to_string(pa->features.length()) + " keypoints)\n" +
                       "b: " + b->motion.name + " (" + std::to_string(b->motion.frame_count) +
                       " frames, " + std::to_string(pb->features.length()) + " keypoints)\n";
    if (options.partial) {
      text += "segment: frames of " + searched_clip.motion.name + " (the longer clip)\n";
    }
    text += table.Render();
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
