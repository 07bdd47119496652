// Status codes as Python exceptions: see errors.h.
#include "python/src/errors.h"

#include <array>
#include <string>

namespace py = pybind11;

namespace mocapdb::python {
namespace {

struct ErrorClass {
  StatusCode code;
  const char* name;
  PyObject* extra_base;  // a builtin it also derives from, or null
  const char* doc;
};

// Filled by RegisterErrors; index = StatusCode value. Module-lifetime references.
std::array<PyObject*, 8> classes{};

}  // namespace

void ThrowInvalid(std::string_view place, std::string_view fault) {
  throw StatusError(Status::InvalidArgument(place, fault));
}

void RegisterErrors(py::module_& m) {
  PyObject* base = PyErr_NewExceptionWithDoc(
      "mocapdb.Error",
      "Base class of every mocapdb error. str(e) is the C++ message (\"place: fault\"); "
      "e.code is the Status code's name.",
      PyExc_Exception, nullptr);
  if (base == nullptr) throw py::error_already_set();
  PyObject_SetAttrString(base, "code", py::str("Error").ptr());
  m.add_object("Error", py::handle(base));
  const ErrorClass kClasses[] = {
      {StatusCode::kInvalidArgument, "InvalidInput", PyExc_ValueError,
       "The caller's input is malformed: a bad file, argument, array or SQL filter."},
      {StatusCode::kNotFound, "NotFound", PyExc_LookupError,
       "A named archive, file, motion, joint or label does not exist."},
      {StatusCode::kCorruption, "Corruption", nullptr, "Stored data fails its own checks."},
      {StatusCode::kIOError, "IOError", PyExc_OSError,
       "The operating system or SQLite could not read or write."},
      {StatusCode::kBusy, "Busy", nullptr,
       "The archive is locked by another writer beyond the busy timeout."},
      {StatusCode::kNotSupported, "NotSupported", nullptr,
       "Valid input this version cannot handle, or a write to an archive opened read-only."},
      {StatusCode::kInternal, "Internal", nullptr, "A bug: an invariant of mocapdb failed."},
  };
  for (const ErrorClass& c : kClasses) {
    const std::string qualified = std::string("mocapdb.") + c.name;
    py::tuple bases = c.extra_base ? py::make_tuple(py::handle(base), py::handle(c.extra_base))
                                   : py::make_tuple(py::handle(base));
    PyObject* cls = PyErr_NewExceptionWithDoc(qualified.c_str(), c.doc, bases.ptr(), nullptr);
    if (cls == nullptr) throw py::error_already_set();
    PyObject_SetAttrString(cls, "code", py::str(std::string(StatusCodeName(c.code))).ptr());
    m.add_object(c.name, py::handle(cls));
    classes[static_cast<size_t>(c.code)] = cls;
  }
  classes[0] = base;
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const StatusError& e) {
      const auto index = static_cast<size_t>(e.status().code());
      PyObject* cls = index < classes.size() && classes[index] ? classes[index] : classes[0];
      PyErr_SetString(cls, std::string(e.status().message()).c_str());
    }
  });
}

}  // namespace mocapdb::python
