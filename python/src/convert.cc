// C++ values as Python values: see convert.h.
#include "python/src/convert.h"

#include "python/src/errors.h"

namespace py = pybind11;

namespace mocapdb::python {

py::dict LabelsDict(const Labels& labels) {
  py::dict out;
  for (const auto& [key, value] : labels) out[py::str(key)] = value;
  return out;
}

py::dict MotionInfoDict(const MotionInfo& info) {
  py::dict d;
  d["id"] = info.id;
  d["name"] = info.name;
  d["format"] = info.format;
  d["frames"] = info.frame_count;
  d["fps"] = info.frame_rate_hz;
  d["duration"] = info.duration_s;
  d["joints"] = info.joint_count;
  d["labels"] = LabelsDict(info.labels);
  d["source"] = info.source;
  d["content_hash"] = info.content_hash;
  d["imported_at"] = info.imported_at;
  // Suggested labels apart from the given ones, only when there are any (as `list --json`).
  if (!info.suggested.empty()) {
    py::dict suggested;
    for (const auto& [key, s] : info.suggested) {
      py::dict e;
      e["value"] = s.value;
      e["confidence"] = s.confidence;
      e["method"] = s.method;
      e["suggested_at"] = s.suggested_at;
      suggested[py::str(key)] = e;
    }
    d["suggested_labels"] = suggested;
  }
  return d;
}

MotionInfo ResolveMotion(const Archive& archive, const MotionRef& ref) {
  if (const int64_t* id = std::get_if<int64_t>(&ref)) return ValueOrThrow(archive.Info(*id));
  return ValueOrThrow(archive.Resolve(std::get<std::string>(ref)));
}

}  // namespace mocapdb::python
