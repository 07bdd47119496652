// File: python/src/objects.h
//
// The C++ objects behind the module's Python classes, shared by the binding files:
//   mocapdb.Motion   -> MotionObject: a motion (read from a file, loaded from an archive or made
//                       from arrays) and its archive id (0 when not stored);
//   mocapdb.Prepared -> PreparedObject: engine::Prepare's result and its PrepareOptionsKey text;
//   mocapdb.Score    -> ScoreObject: one pair's engine::MatchScore and its measure.
// All are immutable once made and held by shared_ptr (pybind11 holders), so a worker thread
// (interruptible.h) can keep them alive while it runs without the GIL.
#ifndef MOCAPDB_PYTHON_SRC_OBJECTS_H_
#define MOCAPDB_PYTHON_SRC_OBJECTS_H_

#include <pybind11/pybind11.h>

#include <cstdint>
#include <memory>
#include <string>

#include "engine/prepare.h"
#include "engine/score.h"
#include "model/motion.h"

namespace mocapdb::python {

struct MotionObject {
  Motion motion;
  int64_t id = 0;  // the archive's id, 0 when not stored
};

struct PreparedObject {
  engine::Prepared prepared;
  std::string key;  // engine::PrepareOptionsKey of the options used
};

struct ScoreObject {
  engine::Measure measure = engine::Measure::kAltk;
  engine::MatchScore score;
  bool has_path = false;  // the path was asked for (an empty path is then a real answer)
};

// Registration of each file's names in the module.
void RegisterMotion(pybind11::module_& m);
void RegisterEngine(pybind11::module_& m);
void RegisterArchive(pybind11::module_& m);

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_OBJECTS_H_
