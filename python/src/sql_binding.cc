// Archive.sql(statement, write=False): the rows of the last statement with columns as a list of
// dicts (column -> value; NULL -> None, blobs -> bytes). A SQLite archive runs sql_runner.h on a
// connection of its own; a PostgreSQL archive runs storage/postgres_sql.h (as `mocapdb sql`)
// on the archive's connection (int2/4/8 -> int, float4/8 and numeric -> float, bool -> 1 / 0,
// bytea -> bytes, every other type -> its text). The archive handle is checked first (a
// read-only archive refuses write=True with NotSupported) and its session dropped after a write.
// Ctrl-C stops the statement (SQLite: interrupted; PostgreSQL: cancelled on the server) and
// raises KeyboardInterrupt.
#include <pybind11/stl.h>

#include <functional>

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
        StopFlag stop = MakeStopFlag();
        SqlRows rows = RunInterruptible(
            [h, statement, write, stop] {
              std::lock_guard<std::mutex> lock(h->mutex());
              if (write) h->CheckWritable();
              std::function<bool()> cancelled = [stop] { return stop->load(); };
              SqlRows out;
              if (IsPostgresLocation(h->path())) {
                PostgresSqlOptions options;
                options.write = write;
                options.read_only_hint = "(read-only: pass write=True to change the archive)";
                options.cancelled = cancelled;
                out = ToSqlRows(
                    ValueOrThrow(RunPostgresSql(h->archive(), h->path(), statement, options)));
              } else {
                out = ValueOrThrow(RunSql(h->path(), statement, write, cancelled));
              }
              if (write) h->Changed();
              return out;
            },
            stop);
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
