// The engine on arrays: mocapdb.prepare, mocapdb.dtw / altk / amss / partial, and the Prepared
// and Score classes. A scorer's argument is a Prepared (its poses for DTW and AMSS, its keypoint
// features for A-LTK: no copy, paths in the motion's original frames) or a (frames, dims)
// float32/float64 array (copied once, frames 0..n-1). Dimensions must agree (InvalidInput; the
// engine itself would abort on a programmer error, so the binding checks first). Pairs of more
// than kInterruptibleCells cells run interruptibly on a worker (interruptible.h); smaller ones
// on the calling thread without the GIL.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>

#include <optional>

#include "engine/partial.h"
#include "engine/prepare.h"
#include "engine/scorer.h"
#include "python/src/arrays.h"
#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "python/src/objects.h"
#include "python/src/prepare_options.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

// About 5 ms of DTW: below it a worker thread's start (~20 us) would be a visible share.
constexpr double kInterruptibleCells = 4e6;

// A scorer's argument, owned so that a worker may outlive the call (interruptible.h).
struct SequenceArg {
  std::shared_ptr<const void> owner;
  const engine::FeatureSequence* sequence = nullptr;
};

SequenceArg ToSequence(py::handle object, engine::Measure measure, const std::string& place) {
  if (py::isinstance<PreparedObject>(object)) {
    auto prepared = object.cast<std::shared_ptr<PreparedObject>>();
    return {prepared, &engine::SequenceFor(prepared->prepared, measure)};
  }
  auto owned = std::make_shared<engine::FeatureSequence>(SequenceFromArray(object, place));
  return {owned, owned.get()};
}

void CheckPair(const SequenceArg& a, const SequenceArg& b, const std::string& function) {
  if (a.sequence->dims() != b.sequence->dims()) {
    ThrowInvalid(function, "a has " + std::to_string(a.sequence->dims()) + " dims per row, b has " +
                               std::to_string(b.sequence->dims()) + ": they must be equal");
  }
}

template <typename F>
auto RunScorer(const SequenceArg& a, const SequenceArg& b, F work) -> decltype(work()) {
  const double cells = static_cast<double>(a.sequence->length()) * b.sequence->length();
  if (cells > kInterruptibleCells) return RunInterruptible([a, b, work] { return work(); });
  return RunWithoutGil(work);
}

ScoreObject Score(engine::Measure measure, py::handle a_object, py::handle b_object, bool path,
                  const engine::ScoreOptions& options_in) {
  const std::string name = std::string(engine::MeasureName(measure)) + "()";
  SequenceArg a = ToSequence(a_object, measure, name + ": argument a");
  SequenceArg b = ToSequence(b_object, measure, name + ": argument b");
  CheckPair(a, b, name);
  engine::ScoreOptions options = options_in;
  options.want_path = path;
  return RunScorer(a, b, [a, b, measure, options, path] {
    return ScoreObject{measure, engine::ScoreSequences(measure, *a.sequence, *b.sequence, options),
                       path};
  });
}

std::shared_ptr<PreparedObject> Prepare(py::handle motion, const std::string& preset,
                                        const std::optional<std::string>& key) {
  engine::PrepareOptions options = PrepareOptionsFrom("prepare()", preset, key);
  if (!py::isinstance<MotionObject>(motion)) {
    ThrowInvalid("prepare(): argument motion",
                 "expected a mocapdb.Motion (mocapdb.read, Archive.motion or Motion(positions, "
                 "joints, parents, fps)), got " +
                     std::string(py::str(py::type::handle_of(motion).attr("__name__"))));
  }
  auto source = motion.cast<std::shared_ptr<MotionObject>>();
  auto out = std::make_shared<PreparedObject>();
  out->key = engine::PrepareOptionsKey(options);
  out->prepared =
      ValueOrThrow(RunWithoutGil([&] { return engine::Prepare(source->motion, options); }));
  return out;
}

py::array_t<int64_t> Frames(const std::vector<int>& frames) {
  py::array_t<int64_t> out(static_cast<py::ssize_t>(frames.size()));
  auto w = out.mutable_unchecked<1>();
  for (size_t i = 0; i < frames.size(); ++i) w(i) = frames[i];
  return out;
}

engine::Measure MeasureArg(const std::string& name, const std::string& place) {
  Result<engine::Measure> m = engine::ParseMeasure(name);
  if (!m.ok()) throw StatusError(m.status().WithContext(place));
  return *m;
}

}  // namespace

void RegisterEngine(py::module_& m) {
  py::class_<PreparedObject, std::shared_ptr<PreparedObject>>(
      m, "Prepared",
      "A motion prepared for comparison (mocapdb.prepare): the normalised poses of every frame "
      "(what DTW and AMSS compare) and the A-LTK local features at the keypoints.")
      .def_property_readonly(
          "poses",
          [](py::object self) {
            const auto& p = self.cast<const PreparedObject&>().prepared.poses;
            return MatrixView(p.features, {p.length(), p.dims()}, self);
          },
          "Normalised poses, read-only float32 (frames, dims), no copy.")
      .def_property_readonly(
          "pose_frames", [](const PreparedObject& o) { return Frames(o.prepared.poses.frames); },
          "The original frame of each pose row (int64).")
      .def_property_readonly(
          "features",
          [](py::object self) {
            const auto& f = self.cast<const PreparedObject&>().prepared.features;
            return MatrixView(f.features, {f.length(), f.dims()}, self);
          },
          "A-LTK local features at the keypoints, read-only float32 (keypoints, dims), no copy.")
      .def_property_readonly(
          "keypoints", [](const PreparedObject& o) { return Frames(o.prepared.features.frames); },
          "The original frame of each keypoint (int64).")
      .def_property_readonly(
          "joints", [](const PreparedObject& o) { return o.prepared.joints; },
          "Indices of the joints used, ascending.")
      .def_property_readonly(
          "key", [](const PreparedObject& o) { return o.key; },
          "The preparation options as PrepareOptionsKey text.")
      .def("__repr__", [](const PreparedObject& o) {
        return "<mocapdb.Prepared " + std::to_string(o.prepared.poses.length()) + " frames x " +
               std::to_string(o.prepared.poses.dims()) + ", " +
               std::to_string(o.prepared.features.length()) + " keypoints>";
      });

  py::class_<ScoreObject, std::shared_ptr<ScoreObject>>(
      m, "Score", "One pair's similarity: score (larger = more similar), raw score and path.")
      .def_property_readonly(
          "measure", [](const ScoreObject& s) { return std::string(MeasureName(s.measure)); },
          "\"altk\", \"dtw\" or \"amss\".")
      .def_property_readonly(
          "score", [](const ScoreObject& s) { return s.score.score; },
          "Normalised score used for ranking; larger = more similar for every measure.")
      .def_property_readonly(
          "raw_score", [](const ScoreObject& s) { return s.score.raw_score; },
          "The measure's own value (A-LTK: SIM sum; DTW: summed distance; AMSS: DP value).")
      .def_property_readonly(
          "path_cells", [](const ScoreObject& s) { return s.score.path_cells; },
          "Cells on the best path.")
      .def_property_readonly(
          "path",
          [](const ScoreObject& s) -> py::object {
            if (!s.has_path) return py::none();
            return PathArray(s.score.path);
          },
          "(L, 2) int64 array of (a frame, b frame) pairs; None unless path=True was given.")
      .def_property_readonly(
          "segment",
          [](const ScoreObject& s) -> py::object {
            if (s.score.start_frame < 0) return py::none();
            return py::make_tuple(s.score.start_frame, s.score.end_frame);
          },
          "(start_frame, end_frame) of the best segment, inclusive (partial only), else None.")
      .def("__repr__", [](const ScoreObject& s) {
        return "<mocapdb.Score " + std::string(MeasureName(s.measure)) +
               " score=" + std::to_string(s.score.score) +
               " raw_score=" + std::to_string(s.score.raw_score) + ">";
      });

  m.def("prepare", &Prepare, py::arg("motion"), py::arg("preset") = "default",
        py::arg("key") = py::none(),
        "Prepares a Motion for comparison as `mocapdb compare` does: preset \"default\", "
        "\"paper\" or \"positions\", or a PrepareOptionsKey text `key` (wins when given). "
        "Raises InvalidInput or NotFound naming the motion and the fault.");
  m.def(
      "dtw",
      [](py::handle a, py::handle b, bool path, int band) {
        engine::ScoreOptions options;
        options.dtw.band = band;
        return Score(engine::Measure::kDtw, a, b, path, options);
      },
      py::arg("a"), py::arg("b"), py::arg("path") = false, py::arg("band") = -1,
      "DTW of two sequences (Prepared: their poses; or float32/float64 arrays (frames, dims)): "
      "score = -(summed Euclidean distance / path cells), raw_score = the sum. band: Sakoe-Chiba "
      "half-width in rows, -1 = none. O(n m dims); the GIL is released.");
  m.def(
      "altk",
      [](py::handle a, py::handle b, bool path) {
        return Score(engine::Measure::kAltk, a, b, path, {});
      },
      py::arg("a"), py::arg("b"), py::arg("path") = false,
      "A-LTK similarity (Prepared: their keypoint features; or arrays (frames, dims)): "
      "raw_score = SIM(A, B), score = raw_score / path cells in [-1, 1]. O(n m dims).");
  m.def(
      "amss",
      [](py::handle a, py::handle b, bool path, const std::string& form) {
        engine::ScoreOptions options;
        if (form == "slope-limited") {
          options.amss.form = engine::AmssForm::kSlopeLimited;
        } else if (form != "unconstrained") {
          ThrowInvalid("amss(): form \"" + form + "\"", "expected unconstrained or slope-limited");
        }
        return Score(engine::Measure::kAmss, a, b, path, options);
      },
      py::arg("a"), py::arg("b"), py::arg("path") = false, py::arg("form") = "unconstrained",
      "AMSS similarity of the frame differences (Prepared: their poses; or arrays (frames, "
      "dims)): score in [0, 1]. form: \"unconstrained\" (default) or \"slope-limited\".");
  m.def(
      "partial",
      [](py::handle query, py::handle motion, const std::string& measure_name,
         std::optional<int> slide, bool path) {
        const engine::Measure measure = MeasureArg(measure_name, "partial(): measure");
        SequenceArg q = ToSequence(query, measure, "partial(): argument query");
        SequenceArg s = ToSequence(motion, measure, "partial(): argument motion");
        CheckPair(q, s, "partial()");
        engine::PartialOptions partial;
        if (slide) {
          partial.mode = engine::PartialMode::kSlidingWindow;
          partial.slide = *slide;
        }
        engine::ScoreOptions options;
        options.want_path = path;
        Result<engine::MatchScore> r = RunScorer(q, s, [q, s, measure, partial, options] {
          return engine::PartialMatch(measure, *q.sequence, *s.sequence, partial, options);
        });
        return ScoreObject{measure, ValueOrThrow(std::move(r)), path};
      },
      py::arg("query"), py::arg("motion"), py::arg("measure") = "altk",
      py::arg("slide") = py::none(), py::arg("path") = false,
      "The best segment of the longer `motion` for the whole `query` (the paper's section 3.2): "
      "open-begin/open-end subsequence alignment, or sliding windows every `slide` frames. "
      "Score.segment gives the frames. Raises InvalidInput when the query is longer.");
}

}  // namespace mocapdb::python
