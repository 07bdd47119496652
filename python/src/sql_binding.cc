// Archive.sql(statement, write=False): sql_runner.h's rows as a list of dicts (column -> value;
// NULL -> None, blobs -> bytes). The archive handle is checked first (a read-only archive
// refuses write=True with NotSupported) and its session dropped after a write.
#include <pybind11/stl.h>

#include "python/src/archive_handle.h"
#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "python/src/sql_runner.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

py::object ToPython(const SqlValue& v) {
  if (const auto* i = std::get_if<int64_t>(&v)) return py::int_(*i);
  if (const auto* d = std::get_if<double>(&v)) return py::float_(*d);
  if (const auto* s = std::get_if<std::string>(&v)) {
    // Text that is not UTF-8 (SQLite does not check) comes back with replacement characters.
    PyObject* text = PyUnicode_DecodeUTF8(s->data(), static_cast<Py_ssize_t>(s->size()), "replace");
    if (text == nullptr) throw py::error_already_set();
    return py::reinterpret_steal<py::object>(text);
  }
  if (const auto* b = std::get_if<SqlBlob>(&v)) return py::bytes(b->bytes);
  return py::none();
}

}  // namespace

void AddSqlMethods(ArchiveClass& c) {
  c.def(
      "sql",
      [](const std::shared_ptr<ArchiveHandle>& h, const std::string& statement, bool write) {
        SqlRows rows = RunInterruptible([h, statement, write] {
          std::lock_guard<std::mutex> lock(h->mutex());
          if (write) h->CheckWritable();
          SqlRows out = ValueOrThrow(RunSql(h->path(), statement, write));
          if (write) h->Changed();
          return out;
        });
        py::list out;
        for (const auto& row : rows.rows) {
          py::dict d;
          for (size_t i = 0; i < row.size(); ++i) d[py::str(rows.columns[i])] = ToPython(row[i]);
          out.append(d);
        }
        return out;
      },
      py::arg("statement"), py::arg("write") = false);
}

}  // namespace mocapdb::python
