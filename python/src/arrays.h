// File: python/src/arrays.h
//
// numpy arrays in and out of the engine's types. Input: the whole-sequence scorers (dtw, altk,
// amss) read a C-contiguous float32 (frames, dims) array where it lies (ArrayInPlace: an
// engine::SequenceView over the array's buffer, plus its row norms, frames*4 bytes); every other
// array (float64, which the engine's float32 kernels cannot read, or any other layout) is
// converted once into an engine::FeatureSequence (SequenceFromArray: frames 0..n-1, norms
// computed), O(frames x dims), against the O(n m dims) of every scorer; partial() always
// converts (its windows are sequences of their own). Output: matrices are handed to numpy
// without a copy (the array keeps the C++ owner alive through its base object); paths are copied
// into (L, 2) int64 arrays.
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

// A C-contiguous float32 (frames, dims) array read in place: a reference to the array, its
// buffer and its row norms (computed as engine::ComputeNorms does, so scores equal those of a
// copy). The reference is dropped with the GIL taken, so a worker thread may release it.
struct ArrayRows {
  ArrayRows(pybind11::array array, int rows, int cols);
  ~ArrayRows();
  ArrayRows(const ArrayRows&) = delete;
  ArrayRows& operator=(const ArrayRows&) = delete;

  engine::SequenceView view() const { return {data, rows, cols, norms.data()}; }

  PyObject* array = nullptr;  // a strong reference
  const float* data = nullptr;
  int rows = 0;
  int cols = 0;
  Eigen::VectorXf norms;
};

// The same checks and errors as SequenceFromArray; returns the array read in place when it is a
// C-contiguous, aligned float32 (frames, dims) array, else null (the caller converts it with
// SequenceFromArray). The values must not change while a scorer reads them (the GIL is
// released): a numpy array written by another thread meanwhile gives that thread's values.
std::shared_ptr<const ArrayRows> ArrayInPlace(pybind11::handle object, std::string_view place);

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
