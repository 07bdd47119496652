// The extension module mocapdb._mocapdb: the C++ side of the mocapdb Python package
// (python/mocapdb/__init__.py re-exports it). One registration function per binding file.
#include <pybind11/pybind11.h>

#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "python/src/objects.h"

PYBIND11_MODULE(_mocapdb, m) {
  m.doc() = "mocapdb's C++ engine and archive (use the mocapdb package, not this module)";
  mocapdb::python::RegisterErrors(m);
  mocapdb::python::RegisterMotion(m);
  mocapdb::python::RegisterEngine(m);
  mocapdb::python::RegisterArchive(m);
  m.def("_wait_for_workers", &mocapdb::python::WaitForWorkers,
        "Waits until no interrupted call's worker runs (registered with atexit).");
  pybind11::module_::import("atexit").attr("register")(m.attr("_wait_for_workers"));
}
