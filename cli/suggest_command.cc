// `mocapdb suggest DB --label KEY`: labels suggested for unlabelled motions by a weighted vote
// of their nearest labelled motions (search/label_vote.h), printed, stored as suggested labels
// (--apply, one transaction), or calibrated by leave-one-out (--calibrate [--folds KEY2]).
#include <cairo.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/commands.h"
#include "cli/exit_codes.h"
#include "cli/motion_json.h"
#include "cli/output.h"
#include "cli/pictures.h"
#include "engine/scorer.h"
#include "search/label_vote.h"
#include "search/search_session.h"

namespace mocapdb::cli {
namespace {

// The --min-confidence of --apply when none is given: chosen by leave-one-out on the Bandai
// clips, on folds of `style` (docs/accuracy.md, "Suggested labels", has the table and the
// command).
constexpr double kDefaultMinConfidence = 0.7;

// The thresholds of --calibrate: 0, 0.05, ..., 1.
std::vector<double> CalibrationThresholds() {
  std::vector<double> t;
  for (int i = 0; i <= 20; ++i) t.push_back(i / 20.0);
  return t;
}

std::string SqlLiteral(const std::string& text) {
  std::string out = "'";
  for (char c : text) {
    out.push_back(c);
    if (c == '\'') out.push_back('\'');
  }
  return out + "'";
}

nlohmann::json ProportionJson(const search::Proportion& p) {
  return {{"value", p.value}, {"lower", p.lower}, {"upper", p.upper}};
}

nlohmann::json RowJson(const search::CalibrationRow& r) {
  return {{"threshold", r.threshold},
          {"applied", r.applied},
          {"correct", r.correct},
          {"precision", ProportionJson(r.precision)},
          {"coverage", ProportionJson(r.coverage)}};
}

std::string Percent(const search::Proportion& p) {
  char text[64];
  std::snprintf(text, sizeof(text), "%.1f (%.1f-%.1f)", 100 * p.value, 100 * p.lower,
                100 * p.upper);
  return text;
}

std::string NeighboursText(const search::Vote& vote) {
  std::string out;
  for (const search::VoteNeighbour& n : vote.neighbours) {
    if (!out.empty()) out += ' ';
    out += std::to_string(n.motion_id) + "=" + n.value;
  }
  return out;
}

// The calibration curves with cairo (as cli/pictures.cc draws `render`): precision and
// coverage (%) against the threshold, their 95 % Wilson intervals as bands, the target
// precision as a dashed line and the held-out choice as a vertical line. PNG or SVG by the
// extension; InvalidArgument for another, IOError when cairo cannot write.
Status WriteCalibrationPlot(const std::vector<search::CalibrationRow>& rows, double target,
                            double chosen, const std::string& title,
                            const std::filesystem::path& out) {
  const std::string ext = out.extension().string();
  if (ext != ".png" && ext != ".svg") {
    return Status::InvalidArgument(out.string(), "the plot must be a .png or .svg file");
  }
  constexpr int kWidth = 720, kHeight = 420;
  constexpr double kLeft = 60, kRight = 20, kTop = 40, kBottom = 50;
  cairo_surface_t* surface = CreatePictureSurface(out, kWidth, kHeight);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  const double w = kWidth - kLeft - kRight, h = kHeight - kTop - kBottom;
  const auto x = [&](double t) { return kLeft + t * w; };
  const auto y = [&](double p) { return kTop + (1 - p) * h; };
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, 12);
  // Grid and axes: every 0.1 of the threshold, every 10 % of the share.
  cairo_set_line_width(cr, 1);
  for (int i = 0; i <= 10; ++i) {
    cairo_set_source_rgb(cr, 0.88, 0.88, 0.88);
    cairo_move_to(cr, x(i / 10.0), y(0));
    cairo_line_to(cr, x(i / 10.0), y(1));
    cairo_move_to(cr, x(0), y(i / 10.0));
    cairo_line_to(cr, x(1), y(i / 10.0));
    cairo_stroke(cr);
    cairo_set_source_rgb(cr, 0.2, 0.2, 0.2);
    char text[16];
    std::snprintf(text, sizeof(text), "%.1f", i / 10.0);
    cairo_move_to(cr, x(i / 10.0) - 8, y(0) + 16);
    cairo_show_text(cr, text);
    std::snprintf(text, sizeof(text), "%d %%", 10 * i);
    cairo_move_to(cr, 14, y(i / 10.0) + 4);
    cairo_show_text(cr, text);
  }
  cairo_move_to(cr, x(0.5) - 60, kHeight - 12);
  cairo_show_text(cr, "minimum confidence");
  cairo_set_font_size(cr, 14);
  cairo_move_to(cr, kLeft, 24);
  cairo_show_text(cr, title.c_str());
  // Bands, then lines: precision blue, coverage orange.
  const auto curve = [&](auto value, auto lower, auto upper, double r, double g, double b) {
    if (rows.empty()) return;
    cairo_set_source_rgba(cr, r, g, b, 0.18);
    cairo_move_to(cr, x(rows[0].threshold), y(upper(rows[0])));
    for (const auto& row : rows) cairo_line_to(cr, x(row.threshold), y(upper(row)));
    for (auto it = rows.rbegin(); it != rows.rend(); ++it) {
      cairo_line_to(cr, x(it->threshold), y(lower(*it)));
    }
    cairo_close_path(cr);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, r, g, b);
    cairo_set_line_width(cr, 2);
    cairo_move_to(cr, x(rows[0].threshold), y(value(rows[0])));
    for (const auto& row : rows) cairo_line_to(cr, x(row.threshold), y(value(row)));
    cairo_stroke(cr);
  };
  using Row = search::CalibrationRow;
  curve([](const Row& r) { return r.precision.value; },
        [](const Row& r) { return r.precision.lower; },
        [](const Row& r) { return r.precision.upper; }, 0.12, 0.35, 0.75);
  curve([](const Row& r) { return r.coverage.value; },
        [](const Row& r) { return r.coverage.lower; },
        [](const Row& r) { return r.coverage.upper; }, 0.9, 0.45, 0.05);
  const double dash[] = {6, 4};
  cairo_set_dash(cr, dash, 2, 0);
  cairo_set_line_width(cr, 1.5);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_move_to(cr, x(0), y(target));
  cairo_line_to(cr, x(1), y(target));
  cairo_stroke(cr);
  if (chosen >= 0) {
    cairo_set_source_rgb(cr, 0.1, 0.55, 0.2);
    cairo_move_to(cr, x(chosen), y(0));
    cairo_line_to(cr, x(chosen), y(1));
    cairo_stroke(cr);
  }
  cairo_set_dash(cr, nullptr, 0, 0);
  cairo_set_font_size(cr, 12);
  const struct {
    const char* text;
    double r, g, b;
  } legend[] = {{"precision", 0.12, 0.35, 0.75},
                {"coverage", 0.9, 0.45, 0.05},
                {"target precision", 0.3, 0.3, 0.3},
                {"threshold chosen on the other folds", 0.1, 0.55, 0.2}};
  double lx = kLeft + 10;
  for (const auto& item : legend) {
    if (item.text[0] == 't' && item.text[1] == 'h' && chosen < 0) continue;
    cairo_set_source_rgb(cr, item.r, item.g, item.b);
    cairo_rectangle(cr, lx, y(0.12) - 8, 14, 4);
    cairo_fill(cr);
    cairo_move_to(cr, lx + 18, y(0.12) - 3);
    cairo_show_text(cr, item.text);
    cairo_text_extents_t extents;
    cairo_text_extents(cr, item.text, &extents);
    lx += 30 + extents.x_advance;
  }
  cairo_destroy(cr);
  return FinishPictureFile(surface, out);
}

int Calibrate(const SuggestOptions& options, search::SearchSession& session,
              const search::SuggestOptions& suggest) {
  search::SuggestOptions loo = suggest;
  const std::string has_label =
      "id IN (SELECT motion_id FROM labels WHERE key = " + SqlLiteral(options.label) + ")";
  loo.where = options.where.empty() ? has_label : "(" + options.where + ") AND " + has_label;
  Result<std::vector<search::Suggestion>> suggestions = search::SuggestLabels(session, loo);
  if (!suggestions.ok()) return Fail(suggestions.status());
  std::map<int64_t, std::string> fold_of;
  if (!options.folds.empty()) {
    Result<std::vector<MotionInfo>> infos = session.archive().List(loo.where);
    if (!infos.ok()) return Fail(infos.status());
    for (const MotionInfo& info : *infos) {
      const auto it = info.labels.find(options.folds);
      if (it == info.labels.end()) {
        return Fail(Status::InvalidArgument(
            "--folds " + options.folds,
            "motion " + std::to_string(info.id) + " (" + info.name + ") has no such label"));
      }
      fold_of[info.id] = it->second;
    }
  }
  std::vector<search::CalibrationPoint> points;
  for (const search::Suggestion& s : *suggestions) {
    if (s.vote.value.empty()) continue;  // nobody to vote: no suggestion, counted as not covered
    points.push_back({s.vote.confidence, s.vote.value == s.given, fold_of[s.motion_id]});
  }
  // Clips that got no vote at all still count in the coverage's denominator.
  const size_t without_vote = suggestions->size() - points.size();
  for (size_t i = 0; i < without_vote; ++i) points.push_back({-1, false, ""});
  const std::vector<double> thresholds = CalibrationThresholds();
  const std::vector<search::CalibrationRow> rows = search::Calibrate(points, thresholds);
  std::optional<search::HeldOutCalibration> held;
  if (!options.folds.empty()) {
    held = search::CalibrateOnFolds(points, thresholds, options.target_precision,
                                    options.rule == "point" ? search::ThresholdRule::kPoint
                                                            : search::ThresholdRule::kLowerBound);
  }
  if (!options.plot.empty()) {
    const std::string title = "suggest --label " + options.label + ": leave-one-out over " +
                              std::to_string(suggestions->size()) +
                              " motions, k = " + std::to_string(options.k) + ", " + options.measure;
    Status drawn = WriteCalibrationPlot(rows, options.target_precision,
                                        held ? held->held_out.threshold : -1, title, options.plot);
    ReleasePictureCaches();
    if (!drawn.ok()) return Fail(drawn);
  }
  Status written;
  if (options.output.json) {
    nlohmann::json out = {{"archive", ArchiveDisplayName(options.archive)},
                          {"label", options.label},
                          {"k", options.k},
                          {"measure", options.measure},
                          {"motions", suggestions->size()}};
    nlohmann::json table = nlohmann::json::array();
    for (const auto& r : rows) table.push_back(RowJson(r));
    out["thresholds"] = std::move(table);
    if (held) {
      nlohmann::json folds = nlohmann::json::array();
      for (size_t i = 0; i < held->folds.size(); ++i) {
        folds.push_back({{"fold", held->folds[i]}, {"threshold", held->chosen[i]}});
      }
      out["folds"] = {{"key", options.folds},
                      {"target_precision", options.target_precision},
                      {"rule", options.rule},
                      {"chosen", std::move(folds)},
                      {"held_out", RowJson(held->held_out)}};
    }
    written = WriteJson(out, options.output.out);
  } else {
    Table table({"min confidence", "applied", "correct", "precision %", "coverage %"}, {0, 1, 2});
    for (const auto& r : rows) {
      table.AddRow({FormatNumber(r.threshold, 2), std::to_string(r.applied),
                    std::to_string(r.correct), Percent(r.precision), Percent(r.coverage)});
    }
    std::string text = "leave-one-out over " + std::to_string(suggestions->size()) +
                       " motions with a given " + options.label +
                       " (k = " + std::to_string(options.k) + ", " + options.measure + ")\n" +
                       table.Render();
    if (held) {
      std::string chosen;
      for (size_t i = 0; i < held->folds.size(); ++i) {
        chosen += (i ? ", " : "") + held->folds[i] + " " + FormatNumber(held->chosen[i], 2);
      }
      text += "\nthreshold chosen on the other folds of " + options.folds + " (target precision " +
              FormatNumber(100 * options.target_precision, 1) + " %, rule " + options.rule +
              "): " + chosen + "\n";
      text += "held out: " + std::to_string(held->held_out.applied) + " applied, " +
              std::to_string(held->held_out.correct) + " correct; precision " +
              Percent(held->held_out.precision) + " %, coverage " +
              Percent(held->held_out.coverage) + " %; median threshold " +
              FormatNumber(held->held_out.threshold, 2) + "\n";
    }
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace

int RunSuggest(const SuggestOptions& options) {
  if (options.k < 1) {
    return Fail(Status::InvalidArgument("-k " + std::to_string(options.k), "must be at least 1"));
  }
  const double min_confidence =
      options.min_confidence < 0 ? kDefaultMinConfidence : options.min_confidence;
  if (!std::isfinite(options.min_confidence) || options.min_confidence > 1) {
    return Fail(Status::InvalidArgument("--min-confidence " + FormatNumber(options.min_confidence),
                                        "must be in [0, 1]"));
  }
  if (options.calibrate && options.apply) {
    return Fail(Status::InvalidArgument("suggest", "--calibrate and --apply exclude each other"));
  }
  if (!options.plot.empty() && !options.calibrate) {
    return Fail(Status::InvalidArgument("--plot", "needs --calibrate"));
  }
  if (!options.folds.empty() && !options.calibrate) {
    return Fail(Status::InvalidArgument("--folds", "needs --calibrate"));
  }
  if (!(options.target_precision > 0 && options.target_precision <= 1)) {
    return Fail(Status::InvalidArgument(
        "--target-precision " + FormatNumber(options.target_precision), "must be in (0, 1]"));
  }
  Result<engine::Measure> measure = engine::ParseMeasure(options.measure);
  if (!measure.ok()) return Fail(measure.status().WithContext("--measure"));
  // Writable when storing; a read-only open otherwise (a reader may suggest without storing).
  Result<Archive> archive = OpenArchiveForCommand(options.archive, /*writable=*/options.apply);
  if (!archive.ok()) return Fail(archive.status());
  search::SessionOptions session_options;
  session_options.writable = options.apply;
  Result<search::SearchSession> session =
      search::SearchSession::Open(std::move(archive).value(), session_options);
  if (!session.ok()) return Fail(session.status());

  search::SuggestOptions suggest;
  suggest.key = options.label;
  suggest.where = options.where;
  suggest.k = options.k;
  suggest.measure = *measure;
  suggest.threads = options.jobs;
  if (options.calibrate) return Calibrate(options, *session, suggest);

  Result<std::vector<search::Suggestion>> suggestions = search::SuggestLabels(*session, suggest);
  if (!suggestions.ok()) return Fail(suggestions.status());
  int64_t stored = 0;
  int64_t eligible = 0;
  if (options.apply) {
    const std::string method = search::SuggestMethod(suggest, session->stored_configuration().id);
    std::vector<LabelSuggestion> rows;
    for (const search::Suggestion& s : *suggestions) {
      if (s.vote.value.empty() || s.vote.confidence < min_confidence) continue;
      rows.push_back({s.motion_id, options.label, {s.vote.value, s.vote.confidence, method, ""}});
    }
    eligible = static_cast<int64_t>(rows.size());
    Result<int64_t> n = session->archive().PutSuggestedLabels(rows);
    if (!n.ok()) return Fail(n.status());
    stored = *n;
  }
  Status written;
  if (options.output.json) {
    nlohmann::json list = nlohmann::json::array();
    for (const search::Suggestion& s : *suggestions) {
      nlohmann::json neighbours = nlohmann::json::array();
      for (const search::VoteNeighbour& n : s.vote.neighbours) {
        neighbours.push_back({{"motion_id", n.motion_id},
                              {"name", n.name},
                              {"value", n.value},
                              {"score", n.score},
                              {"weight", n.weight}});
      }
      nlohmann::json item = {
          {"motion_id", s.motion_id},
          {"name", s.name},
          {"value", s.vote.value.empty() ? nlohmann::json(nullptr) : nlohmann::json(s.vote.value)},
          {"confidence", s.vote.confidence},
          {"neighbours", std::move(neighbours)}};
      if (!s.given.empty()) item["given"] = s.given;
      list.push_back(std::move(item));
    }
    nlohmann::json out = {{"archive", ArchiveDisplayName(options.archive)},
                          {"label", options.label},
                          {"k", options.k},
                          {"measure", options.measure},
                          {"suggestions", std::move(list)}};
    if (options.apply) {
      out["applied"] = {
          {"min_confidence", min_confidence}, {"eligible", eligible}, {"stored", stored}};
    }
    written = WriteJson(out, options.output.out);
  } else {
    Table table({"id", "name", options.label, "confidence", "neighbours"}, {0, 3});
    for (const search::Suggestion& s : *suggestions) {
      table.AddRow({std::to_string(s.motion_id), s.name, s.vote.value.empty() ? "-" : s.vote.value,
                    FormatNumber(s.vote.confidence, 2), NeighboursText(s.vote)});
    }
    std::string text = table.Render();
    if (options.apply) {
      text += "stored " + std::to_string(stored) + " suggested labels (" +
              std::to_string(eligible) + " with confidence >= " + FormatNumber(min_confidence, 2) +
              "; a motion's given label is never replaced)\n";
    }
    written = WriteOutput(text, options.output.out);
  }
  return written.ok() ? kExitOk : Fail(written);
}

}  // namespace mocapdb::cli
