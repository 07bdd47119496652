// Archive.query: search::SearchSession::Query / QueryStored as `mocapdb query` runs them, with
// the answer in the shape of `mocapdb query --json` (query, configuration, measure, k, where,
// partial, results, timing, passed_filter, candidates, skipped_short, other_layouts,
// comparison, coarse, coarse_filter, exact). Each result has rank, motion_id, name, labels,
// score, raw_score, segment ((start, end) or None), start_frame / end_frame (partial) and path
// ((L, 2) int64 of (query clip frame, motion frame), or None without path=True).
// The clip is a stored motion (int id), a motion file (str or os.PathLike), a mocapdb.Motion,
// or joint positions (frames, joints, 3) on the rig of `skeleton` (a stored motion; default the
// first stored motion with that many joints). The query runs interruptibly (Ctrl-C).
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <optional>

#include "engine/scorer.h"
#include "importers/motion_files.h"
#include "python/src/archive_handle.h"
#include "python/src/arrays.h"
#include "python/src/convert.h"
#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "python/src/objects.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

// What the query clip is, decided with the GIL held.
struct Clip {
  int64_t id = 0;                              // a stored motion, or 0
  std::optional<std::filesystem::path> file;   // a motion file
  std::shared_ptr<const MotionObject> motion;  // a Motion
  std::optional<PoseMatrix> positions;         // joint positions on a stored rig
  std::optional<MotionRef> skeleton;           // whose rig (positions only)
  std::optional<double> fps;                   // positions only
  std::optional<std::pair<int, int>> frames;   // a cut, inclusive
};

Clip ClipFrom(py::handle clip) {
  Clip c;
  if (py::isinstance<py::int_>(clip) ||
      (!py::isinstance<py::array>(clip) && py::hasattr(clip, "__index__"))) {
    PyObject* index = PyNumber_Index(clip.ptr());
    if (index == nullptr) throw py::error_already_set();
    c.id = py::reinterpret_steal<py::int_>(index).cast<int64_t>();
  } else if (py::isinstance<py::str>(clip) || py::hasattr(clip, "__fspath__")) {
    c.file = clip.cast<std::filesystem::path>();
  } else if (py::isinstance<MotionObject>(clip)) {
    c.motion = clip.cast<std::shared_ptr<MotionObject>>();
  } else if (py::isinstance<py::array>(clip)) {
    c.positions = MatrixFromArray(clip, "query(): argument clip", /*allow_3d=*/true,
                                  /*allow_nan=*/true);
  } else {
    ThrowInvalid("query(): argument clip",
                 "expected a motion id, a file path, a mocapdb.Motion or positions (frames, "
                 "joints, 3), got " +
                     std::string(py::str(py::type::handle_of(clip).attr("__name__"))));
  }
  return c;
}

// A motion of the archive's rig for positions: `skeleton`, else the first stored motion with
// as many joints.
Motion MotionOnStoredRig(Archive& archive, const Clip& c) {
  const int joints = static_cast<int>(c.positions->cols() / 3);
  MotionInfo info;
  if (c.skeleton) {
    info = ResolveMotion(archive, *c.skeleton);
  } else {
    bool found = false;
    for (const MotionInfo& i : ValueOrThrow(archive.List())) {
      if (i.joint_count == joints) {
        info = i;
        found = true;
        break;
      }
    }
    if (!found) {
      ThrowInvalid("query(): argument clip", "no stored motion has " + std::to_string(joints) +
                                                 " joints: name the rig with skeleton=");
    }
  }
  Motion rig = ValueOrThrow(archive.Load(info.id));
  if (rig.joint_count() != joints) {
    ThrowInvalid("query(): argument clip",
                 "has " + std::to_string(joints) + " joints, the skeleton of motion " +
                     std::to_string(info.id) + " has " + std::to_string(rig.joint_count()));
  }
  Motion m;
  m.name = "array";
  m.source = "array";
  m.format = "array";
  m.skeleton = rig.skeleton;
  m.frame_rate_hz = c.fps.value_or(rig.frame_rate_hz);
  m.frame_count = static_cast<int>(c.positions->rows());
  m.positions = *c.positions;
  return m;
}

struct Answer {
  search::SearchResult result;
  Configuration configuration;
  // The query's description as `mocapdb query --json` gives it.
  int64_t motion_id = 0;
  std::string source;
  std::string name;
  int first_frame = 0;
  int frames = 0;
};

Answer Run(ArchiveHandle& h, const Clip& c, const search::QueryOptions& q) {
  search::SearchSession& session = h.session();
  Answer a;
  if (c.id != 0) {
    const MotionInfo info = ValueOrThrow(session.archive().Info(c.id));
    int first = -1;
    int last = -1;
    if (c.frames) {
      first = c.frames->first;
      last = c.frames->second;
      if (first < 0 || last < first || last >= info.frame_count) {
        ThrowInvalid(
            "query(): frames (" + std::to_string(first) + ", " + std::to_string(last) + ")",
            "outside motion " + std::to_string(c.id) + "'s frames 0.." +
                std::to_string(info.frame_count - 1));
      }
    }
    a.result = ValueOrThrow(session.QueryStored(c.id, first, last, q));
    a.motion_id = c.id;
    a.name = info.name;
    a.first_frame = std::max(0, first);
    a.frames = first < 0 ? info.frame_count : last - first + 1;
  } else {
    Motion motion;
    if (c.file) {
      motion = ValueOrThrow(ReadMotionFile(*c.file));
      a.source = c.file->string();
    } else if (c.motion) {
      motion = c.motion->motion;
      a.source = motion.source;
    } else {
      motion = MotionOnStoredRig(session.archive(), c);
      a.source = "array";
    }
    if (c.frames) {
      a.first_frame = c.frames->first;
      motion = ValueOrThrow(SliceFrames(motion, c.frames->first, c.frames->second));
    }
    a.name = motion.name;
    a.frames = motion.frame_count;
    a.result = ValueOrThrow(session.Query(motion, q));
  }
  a.configuration = session.stored_configuration();
  return a;
}

py::dict AnswerDict(const Answer& a, const search::QueryOptions& q) {
  const search::SearchResult& r = a.result;
  py::list results;
  int rank = 1;
  for (const search::SearchHit& hit : r.hits) {
    py::dict e;
    e["rank"] = rank++;
    e["motion_id"] = hit.motion_id;
    e["name"] = hit.name;
    e["labels"] = LabelsDict(hit.labels);
    e["score"] = hit.score.score;
    e["raw_score"] = hit.score.raw_score;
    e["segment"] = py::none();
    if (q.partial) {
      e["start_frame"] = hit.score.start_frame;
      e["end_frame"] = hit.score.end_frame;
      e["segment"] = py::make_tuple(hit.score.start_frame, hit.score.end_frame);
    }
    e["path"] = py::none();
    if (q.want_path) {
      std::vector<std::pair<int, int>> path = hit.score.path;
      for (auto& [i, j] : path) i += a.first_frame;  // the query clip's own frames, as the CLI
      e["path"] = PathArray(path);
    }
    results.append(e);
  }
  py::dict query;
  if (a.motion_id != 0) {
    query["motion_id"] = a.motion_id;
  } else {
    query["source"] = a.source;
  }
  query["name"] = a.name;
  query["first_frame"] = a.first_frame;
  query["frames"] = a.frames;
  py::dict configuration;
  configuration["id"] = a.configuration.id;
  configuration["key"] = a.configuration.key;
  py::dict timing;
  timing["prepare_ms"] = r.timing.prepare_ms;
  timing["filter_ms"] = r.timing.filter_ms;
  timing["coarse_ms"] = r.timing.coarse_ms;
  timing["rerank_ms"] = r.timing.rerank_ms;
  timing["total_ms"] = r.timing.total_ms;
  py::dict out;
  out["query"] = query;
  out["configuration"] = configuration;
  out["measure"] = std::string(engine::MeasureName(q.measure));
  out["k"] = q.k;
  out["where"] = q.where;
  out["partial"] = q.partial;
  out["results"] = results;
  out["timing"] = timing;
  out["passed_filter"] = r.passed_filter;
  out["candidates"] = r.candidates;
  out["skipped_short"] = r.skipped_short;
  out["other_layouts"] = r.other_layouts;
  out["comparison"] = r.comparison;
  out["coarse"] = r.coarse_used();
  out["coarse_filter"] = r.coarse_used() ? py::object(py::str(r.coarse_filter)) : py::none();
  out["exact"] = !r.coarse_used();
  return out;
}

}  // namespace

void AddQueryMethods(ArchiveClass& c) {
  c.def(
      "query",
      [](const std::shared_ptr<ArchiveHandle>& h, py::handle clip, const std::string& measure,
         int k, std::optional<std::string> where, bool partial, std::optional<int> slide,
         std::optional<int> candidates, bool exact, bool path,
         std::optional<std::pair<int, int>> frames, std::optional<MotionRef> skeleton,
         std::optional<double> fps) {
        Clip c = ClipFrom(clip);
        c.frames = frames;
        c.skeleton = skeleton;
        c.fps = fps;
        search::QueryOptions q;
        Result<engine::Measure> m = engine::ParseMeasure(measure);
        if (!m.ok()) throw StatusError(m.status().WithContext("query(): measure"));
        q.measure = *m;
        q.k = k;
        q.where = where.value_or("");
        q.partial = partial;
        if (slide) {
          if (*slide <= 0) {
            ThrowInvalid("query(): slide " + std::to_string(*slide),
                         "expected a positive number "
                         "of frames");
          }
          q.partial_options.mode = engine::PartialMode::kSlidingWindow;
          q.partial_options.slide = *slide;
        }
        if (candidates && *candidates < 0) {
          ThrowInvalid("query(): candidates " + std::to_string(*candidates),
                       "must be 0 (the default count) or more");
        }
        q.candidates = candidates.value_or(0);
        q.exact = exact;
        q.want_path = path;
        Answer a = RunInterruptible([h, c, q] {
          std::lock_guard<std::mutex> lock(h->mutex());
          return Run(*h, c, q);
        });
        return AnswerDict(a, q);
      },
      py::arg("clip"), py::arg("measure") = "altk", py::arg("k") = 10,
      py::arg("where") = py::none(), py::arg("partial") = false, py::arg("slide") = py::none(),
      py::arg("candidates") = py::none(), py::arg("exact") = false, py::arg("path") = false,
      py::arg("frames") = py::none(), py::arg("skeleton") = py::none(),
      py::arg("fps") = py::none());
}

}  // namespace mocapdb::python
