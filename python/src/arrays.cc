// numpy arrays in and out of the engine's types: see arrays.h.
#include "python/src/arrays.h"

#include <cmath>
#include <string>

#include "python/src/errors.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

std::string ShapeText(const py::array& a) {
  std::string text = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) {
    text += (d ? ", " : "") + std::to_string(a.shape(d));
  }
  return text + (a.ndim() == 1 ? ",)" : ")");
}

template <typename T>
PoseMatrix CopyRows(const py::array& a, py::ssize_t rows, py::ssize_t cols, std::string_view place,
                    bool allow_nan) {
  // Unchecked element access honours any strides; a (frames, joints, 3) array is read through
  // its own strides as (frames, 3 x joints).
  PoseMatrix out(rows, cols);
  const auto* base = static_cast<const char*>(a.data());
  const bool three = a.ndim() == 3;
  for (py::ssize_t r = 0; r < rows; ++r) {
    for (py::ssize_t c = 0; c < cols; ++c) {
      const char* p =
          three ? base + r * a.strides(0) + (c / 3) * a.strides(1) + (c % 3) * a.strides(2)
                : base + r * a.strides(0) + c * a.strides(1);
      const T v = *reinterpret_cast<const T*>(p);
      if (!std::isfinite(v) && !(allow_nan && std::isnan(v))) {
        ThrowInvalid(place, "value at row " + std::to_string(r) + ", column " + std::to_string(c) +
                                " is " + std::to_string(v) + " (finite values are needed)");
      }
      out(r, c) = static_cast<float>(v);
    }
  }
  return out;
}

}  // namespace

PoseMatrix MatrixFromArray(py::handle object, std::string_view place, bool allow_3d,
                           bool allow_nan) {
  if (!py::isinstance<py::array>(object)) {
    ThrowInvalid(place, "expected a numpy array, got " +
                            std::string(py::str(py::type::handle_of(object).attr("__name__"))));
  }
  py::array a = py::reinterpret_borrow<py::array>(object);
  const bool f32 = a.dtype().is(py::dtype::of<float>());
  const bool f64 = a.dtype().is(py::dtype::of<double>());
  if (!f32 && !f64) {
    ThrowInvalid(place,
                 "expected a float32 or float64 array, got " + std::string(py::str(a.dtype())));
  }
  const bool three = allow_3d && a.ndim() == 3 && a.shape(2) == 3;
  if (a.ndim() != 2 && !three) {
    ThrowInvalid(place, std::string("expected shape (frames, dims)") +
                            (allow_3d ? " or (frames, joints, 3)" : "") + ", got " + ShapeText(a));
  }
  const py::ssize_t rows = a.shape(0);
  const py::ssize_t cols = three ? 3 * a.shape(1) : a.shape(1);
  if (rows < 1 || cols < 1) {
    ThrowInvalid(place, "expected at least one frame and one dimension, got shape " + ShapeText(a));
  }
  return f32 ? CopyRows<float>(a, rows, cols, place, allow_nan)
             : CopyRows<double>(a, rows, cols, place, allow_nan);
}

engine::FeatureSequence SequenceFromArray(py::handle object, std::string_view place,
                                          double frame_rate_hz, bool allow_3d) {
  return engine::MakeSequence(MatrixFromArray(object, place, allow_3d, /*allow_nan=*/false),
                              frame_rate_hz);
}

py::array_t<float> MatrixView(const PoseMatrix& matrix, std::vector<py::ssize_t> shape,
                              py::handle owner) {
  std::vector<py::ssize_t> strides(shape.size());
  py::ssize_t stride = sizeof(float);
  for (size_t d = shape.size(); d-- > 0;) {
    strides[d] = stride;
    stride *= shape[d];
  }
  py::array_t<float> view(shape, strides, matrix.data(), owner);
  // The engine's data is not the user's to change: a write would corrupt cached sequences.
  py::detail::array_proxy(view.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
  return view;
}

py::array_t<int64_t> PathArray(const std::vector<std::pair<int, int>>& path) {
  py::array_t<int64_t> out({static_cast<py::ssize_t>(path.size()), py::ssize_t{2}});
  auto w = out.mutable_unchecked<2>();
  for (size_t i = 0; i < path.size(); ++i) {
    w(i, 0) = path[i].first;
    w(i, 1) = path[i].second;
  }
  return out;
}

}  // namespace mocapdb::python
