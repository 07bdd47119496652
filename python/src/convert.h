// File: python/src/convert.h
//
// C++ values as Python values, in the shapes of the CLI's JSON so that a notebook and
// `mocapdb ... --json` agree field for field:
//   MotionInfoDict  -> `mocapdb list --json` / `info --json`: id, name, format, frames, fps,
//                      duration, joints, labels, source, content_hash, imported_at;
// and the argument form of a motion: an int id or a str id-or-name (ResolveMotion).
// Call with the GIL held, except ResolveMotion (takes none: pure C++).
#ifndef MOCAPDB_PYTHON_SRC_CONVERT_H_
#define MOCAPDB_PYTHON_SRC_CONVERT_H_

#include <pybind11/pybind11.h>

#include <cstdint>
#include <string>
#include <variant>

#include "storage/archive.h"

namespace mocapdb::python {

pybind11::dict LabelsDict(const Labels& labels);
pybind11::dict MotionInfoDict(const MotionInfo& info);

// A motion named by id (int) or by id or name (str).
using MotionRef = std::variant<int64_t, std::string>;
// Archive::Info for an id, Archive::Resolve for a string; their NotFound / InvalidArgument.
MotionInfo ResolveMotion(const Archive& archive, const MotionRef& ref);

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_CONVERT_H_
