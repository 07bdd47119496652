// File: python/src/errors.h
//
// Status codes as Python exceptions (house rule 9: exceptions stay at the edges; this module is
// one such edge). mocapdb.Error is the base class; one subclass per model/status.h code:
//   kInvalidArgument -> InvalidInput (also a ValueError)   kNotFound -> NotFound (a LookupError)
//   kCorruption -> Corruption   kIOError -> IOError (an OSError)   kBusy -> Busy
//   kNotSupported -> NotSupported   kInternal -> Internal
// The Python message is Status::message() unchanged ("place: fault"), and each class has a
// `code` attribute with StatusCodeName ("InvalidArgument", ...).
//
// C++ code of the module reports failures by throwing StatusError (ThrowIfError); the translator
// RegisterErrors installs turns it into the class above while the GIL is held. Thread safety:
// ThrowIfError may run without the GIL (it only builds a C++ exception).
#ifndef MOCAPDB_PYTHON_SRC_ERRORS_H_
#define MOCAPDB_PYTHON_SRC_ERRORS_H_

#include <pybind11/pybind11.h>

#include <exception>
#include <utility>

#include "model/status.h"

namespace mocapdb::python {

// A non-OK Status on its way to Python.
class StatusError : public std::exception {
 public:
  explicit StatusError(Status status) : status_(std::move(status)) {}
  const Status& status() const { return status_; }
  const char* what() const noexcept override { return status_.message().data(); }

 private:
  Status status_;
};

// Throws StatusError for a non-OK status; does nothing for OK.
inline void ThrowIfError(const Status& status) {
  if (!status.ok()) throw StatusError(status);
}

// Returns the value of `result`, or throws StatusError with its status.
template <typename T>
T ValueOrThrow(Result<T> result) {
  if (!result.ok()) throw StatusError(std::move(result).status());
  return std::move(result).value();
}

// Throws InvalidInput "place: fault" (argument checks of the bindings themselves).
[[noreturn]] void ThrowInvalid(std::string_view place, std::string_view fault);

// Creates mocapdb.Error and its subclasses in `m` and installs the StatusError translator.
void RegisterErrors(pybind11::module_& m);

}  // namespace mocapdb::python

#endif  // MOCAPDB_PYTHON_SRC_ERRORS_H_
