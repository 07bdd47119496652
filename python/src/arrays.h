// File: python/src/arrays.h
//
// numpy arrays in and out of the engine's types. Input: a (frames, dims) float32 or float64
// array becomes an engine::FeatureSequence (frames 0..n-1, norms computed). The scorers take
// sequences that own their row-major float32 matrix (engine/feature_sequence.h), so the values
// are copied once, O(frames x dims), against the O(n m dims) of every scorer; the array may have
// any strides. Output: matrices are handed to numpy without a copy (the array keeps the C++
// owner alive through its base object); paths are copied into (L, 2) int64 arrays.
//
// Errors are InvalidInput naming the argument and the fault, e.g.
//   "dtw(): argument a: expected a float32 or float64 array, got int64"
//   "dtw(): argument a: expected shape (frames, dims), got (10,)"
//   "dtw(): argument b: value at row 3, column 2 is nan (the scorers need finite values)"
// Thread safety: call with the GIL held.
#ifndef MOCAPDB_PYTHON_SRC_ARRAYS_H_
#define MOCAPDB_PYTHON_SRC_ARRAYS_H_

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <memory>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/feature_sequence.h"
#include "model/motion.h"

namespace mocapdb::python {

// Checks dtype (float32 / float64), rank and finiteness of `object` and copies it into a
// sequence at `frame_rate_hz`. `place` names the function and argument ("dtw(): argument a").
// With allow_3d, a (frames, joints, 3) array is accepted and read as (frames, 3 x joints).
engine::FeatureSequence SequenceFromArray(pybind11::handle object, std::string_view place,
                                          double frame_rate_hz = 0, bool allow_3d = false);

// The same checks; returns the (frames, dims) matrix (NaN allowed when allow_nan: marker gaps).
PoseMatrix MatrixFromArray(pybind11::handle object, std::string_view place, bool allow_3d,
                           bool allow_nan);

// A read-only float32 view of `matrix`, shape `shape` (its element count must match), kept alive
// by `owner` (any Python object holding the matrix, e.g. the Motion object).
pybind11::array_t<float> MatrixView(const PoseMatrix& matrix, std::vector<pybind11::ssize_t> shape,
                                    pybind11::handle owner);

// The alignment path as an (L, 2) int64 array.
pybind11::array_t<int64_t> PathArray(const std::vector<std::pair<int, int>>& path);

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_ARRAYS_H_
