// mocapdb.Motion and mocapdb.read(): a motion with its skeleton and joint world positions, as
// numpy arrays. positions is a read-only float32 view (frames, joints, 3) of the C++ matrix, no
// copy; joints and parents are lists; labels a dict.
#include <pybind11/numpy.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cmath>
#include <optional>

#include "importers/motion_files.h"
#include "python/src/arrays.h"
#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "python/src/objects.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

// A motion from arrays: joint positions (frames, joints, 3), names and parents (parent before
// child, -1 for the root). Offsets are taken from the first frame (rest pose unknown).
std::shared_ptr<MotionObject> MotionFromArrays(py::handle positions,
                                               const std::vector<std::string>& joints,
                                               const std::vector<int>& parents, double fps,
                                               const std::string& name,
                                               std::optional<std::vector<bool>> end_sites) {
  const std::string place = "Motion(): argument positions";
  PoseMatrix matrix = MatrixFromArray(positions, place, /*allow_3d=*/true, /*allow_nan=*/true);
  if (matrix.cols() != 3 * static_cast<Eigen::Index>(joints.size())) {
    ThrowInvalid(place, "has " + std::to_string(matrix.cols() / 3) + " joints per frame, joints " +
                            "names " + std::to_string(joints.size()));
  }
  if (parents.size() != joints.size()) {
    ThrowInvalid("Motion(): argument parents", "has " + std::to_string(parents.size()) +
                                                   " entries for " + std::to_string(joints.size()) +
                                                   " joints");
  }
  if (end_sites && end_sites->size() != joints.size()) {
    ThrowInvalid("Motion(): argument end_sites", "has " + std::to_string(end_sites->size()) +
                                                     " entries for " +
                                                     std::to_string(joints.size()) + " joints");
  }
  if (!(fps > 0) || !std::isfinite(fps)) {
    ThrowInvalid("Motion(): argument fps", std::to_string(fps) + " is not a positive frame rate");
  }
  auto out = std::make_shared<MotionObject>();
  Motion& m = out->motion;
  m.name = name;
  m.source = name;
  m.format = "array";
  m.frame_rate_hz = fps;
  m.frame_count = static_cast<int>(matrix.rows());
  for (size_t j = 0; j < joints.size(); ++j) {
    Joint joint;
    joint.name = joints[j];
    joint.parent = parents[j];
    // The importers' convention: End Sites are named "<parent>_End" (model/motion.h).
    joint.end_site = end_sites ? (*end_sites)[j]
                               : joint.name.size() > 4 &&
                                     joint.name.compare(joint.name.size() - 4, 4, "_End") == 0;
    if (joint.parent >= static_cast<int>(j) || joint.parent < -1) {
      ThrowInvalid("Motion(): argument parents",
                   "joint " + std::to_string(j) + " (" + joints[j] + ") has parent " +
                       std::to_string(joint.parent) + ": a parent must come before its child");
    }
    for (int axis = 0; axis < 3; ++axis) {
      const float here = matrix(0, 3 * j + axis);
      const float there = joint.parent < 0 ? 0.0f : matrix(0, 3 * joint.parent + axis);
      const double offset = static_cast<double>(here) - there;
      joint.offset[axis] = std::isfinite(offset) ? offset : 0.0;
    }
    m.skeleton.joints.push_back(std::move(joint));
  }
  m.positions = std::move(matrix);
  return out;
}

std::shared_ptr<MotionObject> Read(const std::filesystem::path& path, std::optional<double> fps,
                                   std::optional<std::filesystem::path> asf) {
  ParseOptions options;
  if (fps) options.amc_fps = *fps;
  if (asf) options.asf = *asf;
  auto out = std::make_shared<MotionObject>();
  out->motion = ValueOrThrow(RunWithoutGil([&] { return ReadMotionFile(path, options); }));
  return out;
}

}  // namespace

void RegisterMotion(py::module_& m) {
  py::class_<MotionObject, std::shared_ptr<MotionObject>>(
      m, "Motion",
      "A motion: skeleton (joint names and parents), frame rate and the world position of every "
      "joint in every frame, with its labels. From mocapdb.read(path), Archive.motion(id), or "
      "Motion(positions, joints, parents, fps).")
      .def(py::init(&MotionFromArrays), py::arg("positions"), py::arg("joints"), py::arg("parents"),
           py::arg("fps"), py::arg("name") = "array", py::arg("end_sites") = py::none(),
           "Makes a motion from joint positions (frames, joints, 3), float32 or float64 (NaN marks "
           "a gap), joint names, parent indices (-1 for the root, a parent before its child), "
           "the frame rate in Hz and which joints are End Sites (default: names ending in "
           "\"_End\", as the importers name them; End Sites are left out of the default "
           "preparation). Raises InvalidInput naming the argument at fault.")
      .def_property_readonly(
          "id", [](const MotionObject& o) { return o.id; }, "Archive id; 0 when not stored.")
      .def_property_readonly(
          "name", [](const MotionObject& o) { return o.motion.name; }, "Display name.")
      .def_property_readonly(
          "source", [](const MotionObject& o) { return o.motion.source; }, "Where it came from.")
      .def_property_readonly(
          "format", [](const MotionObject& o) { return o.motion.format; },
          "\"bvh\", \"asf/amc\", \"c3d\", \"trc\" or \"array\".")
      .def_property_readonly(
          "fps", [](const MotionObject& o) { return o.motion.frame_rate_hz; }, "Frames per second.")
      .def_property_readonly(
          "frames", [](const MotionObject& o) { return o.motion.frame_count; }, "Number of frames.")
      .def_property_readonly(
          "joints",
          [](const MotionObject& o) {
            std::vector<std::string> names;
            for (const Joint& j : o.motion.skeleton.joints) names.push_back(j.name);
            return names;
          },
          "Joint names in skeleton order (End Sites are joints \"<parent>_End\").")
      .def_property_readonly(
          "parents",
          [](const MotionObject& o) {
            std::vector<int> parents;
            for (const Joint& j : o.motion.skeleton.joints) parents.push_back(j.parent);
            return parents;
          },
          "Parent index of each joint; -1 for the root.")
      .def_property_readonly(
          "positions",
          [](py::object self) {
            const MotionObject& o = self.cast<const MotionObject&>();
            return MatrixView(o.motion.positions,
                              {o.motion.positions.rows(), o.motion.joint_count(), 3}, self);
          },
          "Joint world positions, a read-only float32 array (frames, joints, 3) in the file's "
          "units, without a copy (it keeps the motion alive). NaN marks a marker gap.")
      .def_property_readonly(
          "end_sites",
          [](const MotionObject& o) {
            std::vector<bool> ends;
            for (const Joint& j : o.motion.skeleton.joints) ends.push_back(j.end_site);
            return ends;
          },
          "Whether each joint is an End Site (a position without channels).")
      .def_property_readonly(
          "labels", [](const MotionObject& o) { return o.motion.labels; }, "Labels as a dict.")
      .def("__repr__", [](const MotionObject& o) {
        return "<mocapdb.Motion " + std::to_string(o.id) + " '" + o.motion.name +
               "': " + std::to_string(o.motion.frame_count) + " frames, " +
               std::to_string(o.motion.joint_count()) + " joints>";
      });
  m.def("read", &Read, py::arg("path"), py::arg("fps") = py::none(), py::arg("asf") = py::none(),
        "Reads a motion file (BVH, ASF/AMC, C3D, TRC; the format told from the content). fps: "
        "the frame rate of an AMC file (default 120); asf: its skeleton file. Raises IOError, "
        "InvalidInput (naming the file and line) or NotSupported.");
}

}  // namespace mocapdb::python
