// mocapdb._Archive (wrapped by mocapdb.Archive in archive.py): open, list, info, motion, remove,
// set_label, config and reindex. Each method takes the handle's mutex without the GIL, does its
// C++ part, and converts to Python values after taking the GIL back.
#include <pybind11/stl.h>

#include <optional>
#include <vector>

#include "engine/summary.h"
#include "python/src/archive_handle.h"
#include "python/src/convert.h"
#include "python/src/errors.h"
#include "python/src/interruptible.h"
#include "python/src/objects.h"
#include "python/src/prepare_options.h"
#include "search/configuration.h"

namespace py = pybind11;

namespace mocapdb::python {
namespace {

using Handle = std::shared_ptr<ArchiveHandle>;

// The configuration a config() call asks for, relative to the defaults (as `mocapdb config`).
search::SearchConfig WantedConfig(const std::optional<std::string>& preset,
                                  const std::optional<std::string>& key,
                                  const std::optional<std::string>& summary,
                                  std::optional<int> segments) {
  search::SearchConfig config = search::DefaultSearchConfig();
  if (preset || key)
    config.prepare = PrepareOptionsFrom("config()", preset.value_or("default"), key);
  if (summary == "statistics") {
    config.summary.kind = engine::SummaryKind::kStatistics;
  } else if (summary == "paa") {
    config.summary.kind = engine::SummaryKind::kPiecewiseAggregate;
  } else if (summary) {
    ThrowInvalid("config(): summary \"" + *summary + "\"", "expected paa or statistics");
  }
  if (segments) {
    if (config.summary.kind != engine::SummaryKind::kPiecewiseAggregate) {
      ThrowInvalid("config(): segments", "applies to summary \"paa\" only");
    }
    config.summary.segments = *segments;
  }
  ThrowIfError(engine::ValidateSummaryOptions(config.summary));
  return config;
}

struct ConfigReport {
  Configuration current;
  std::vector<Configuration> all;
  search::SearchConfig parsed;
  int64_t motions = 0;
  bool changed = false;
};

py::dict ConfigDict(const ConfigReport& r) {
  py::list configs;
  for (const Configuration& c : r.all) {
    py::dict d;
    d["id"] = c.id;
    d["key"] = c.key;
    d["created_at"] = c.created_at;
    d["current"] = c.current;
    d["prepared"] = c.prepared;
    d["stale"] = !c.current;
    configs.append(d);
  }
  py::dict current;
  current["id"] = r.current.id;
  current["key"] = r.current.key;
  current["prepare"] = engine::PrepareOptionsKey(r.parsed.prepare);
  current["summary"] = search::SummaryName(r.parsed.summary);
  current["created_at"] = r.current.created_at;
  py::dict out;
  out["configuration"] = current;
  out["changed"] = r.changed;
  out["motions"] = r.motions;
  out["prepared"] = r.current.prepared;
  out["missing"] = r.motions - r.current.prepared;
  out["configurations"] = configs;
  return out;
}

ConfigReport Config(ArchiveHandle& h, const std::optional<search::SearchConfig>& wanted) {
  ConfigReport r;
  Archive& archive = h.archive();
  Result<search::CurrentConfig> before =
      search::EnsureCurrentConfiguration(&archive, !h.read_only() && !wanted);
  if (wanted) {
    r.changed = !before.ok() || !(before->config == *wanted);
    ValueOrThrow(search::SetConfiguration(&archive, *wanted));
    h.Changed();
  } else if (!before.ok()) {
    throw StatusError(before.status());
  }
  Archive& now = h.archive();
  r.current = ValueOrThrow(now.CurrentConfiguration());
  r.all = ValueOrThrow(now.Configurations());
  r.parsed = ValueOrThrow(search::ParseConfigurationKey(r.current.key));
  r.motions = now.motion_count();
  return r;
}

py::dict ReindexDict(const search::ReindexReport& r) {
  py::dict d;
  d["motions"] = r.motions;
  d["up_to_date"] = r.up_to_date;
  d["prepared"] = r.prepared;
  d["failures"] = r.failures;
  d["index_points"] = r.index_points;
  d["window_points"] = r.window_points;
  d["seconds"] = r.seconds;
  return d;
}

}  // namespace

void RegisterArchive(py::module_& m) {
  ArchiveClass c(m, "_Archive", "The C++ side of mocapdb.Archive (use mocapdb.open).");
  c.def_static(
       "open",
       [](const std::string& path, bool create, bool read_only) {
         return RunWithoutGil([&] { return ArchiveHandle::Open(path, create, read_only); });
       },
       py::arg("path"), py::arg("create") = false, py::arg("read_only") = false)
      .def_property_readonly("path", &ArchiveHandle::path)
      .def_property_readonly("read_only", &ArchiveHandle::read_only)
      .def(
          "list",
          [](const Handle& h, const std::string& where) {
            std::vector<MotionInfo> infos = RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              return ValueOrThrow(h->archive().List(where));
            });
            py::list out;
            for (const MotionInfo& info : infos) out.append(MotionInfoDict(info));
            return out;
          },
          py::arg("where") = "")
      .def(
          "info",
          [](const Handle& h, const MotionRef& ref) {
            MotionInfo info = RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              return ResolveMotion(h->archive(), ref);
            });
            return MotionInfoDict(info);
          },
          py::arg("id_or_name"))
      .def(
          "motion",
          [](const Handle& h, const MotionRef& ref) {
            return RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              const MotionInfo info = ResolveMotion(h->archive(), ref);
              auto out = std::make_shared<MotionObject>();
              out->motion = ValueOrThrow(h->archive().Load(info.id));
              out->id = info.id;
              return out;
            });
          },
          py::arg("id_or_name"))
      .def(
          "remove",
          [](const Handle& h, const std::vector<MotionRef>& refs) {
            RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              std::vector<int64_t> ids;
              for (const MotionRef& ref : refs) ids.push_back(ResolveMotion(h->archive(), ref).id);
              ThrowIfError(h->archive().Remove(ids));
              h->Changed();
            });
          },
          py::arg("ids"))
      .def(
          "set_label",
          [](const Handle& h, const MotionRef& ref, const std::string& key,
             const std::string& value) {
            RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              const int64_t id = ResolveMotion(h->archive(), ref).id;
              ThrowIfError(h->archive().SetLabel(id, key, value));
              h->Changed();
            });
          },
          py::arg("id_or_name"), py::arg("key"), py::arg("value"))
      .def(
          "accept_suggested_label",
          [](const Handle& h, const MotionRef& ref, const std::string& key) {
            return RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              const int64_t id = ResolveMotion(h->archive(), ref).id;
              std::string value = ValueOrThrow(h->archive().AcceptSuggestedLabel(id, key));
              h->Changed();
              return value;
            });
          },
          py::arg("id_or_name"), py::arg("key"))
      .def(
          "reject_suggested_label",
          [](const Handle& h, const MotionRef& ref, const std::string& key) {
            RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              const int64_t id = ResolveMotion(h->archive(), ref).id;
              ThrowIfError(h->archive().RejectSuggestedLabel(id, key));
              h->Changed();
            });
          },
          py::arg("id_or_name"), py::arg("key"))
      .def(
          "config",
          [](const Handle& h, std::optional<std::string> preset, std::optional<std::string> key,
             std::optional<std::string> summary, std::optional<int> segments, bool reset) {
            std::optional<search::SearchConfig> wanted;
            if (reset) {
              wanted = search::DefaultSearchConfig();
            } else if (preset || key || summary || segments) {
              wanted = WantedConfig(preset, key, summary, segments);
            }
            ConfigReport r = RunWithoutGil([&] {
              std::lock_guard<std::mutex> lock(h->mutex());
              return Config(*h, wanted);
            });
            return ConfigDict(r);
          },
          py::arg("preset") = py::none(), py::arg("key") = py::none(),
          py::arg("summary") = py::none(), py::arg("segments") = py::none(),
          py::arg("default") = false)
      .def("reindex", [](const Handle& h) {
        search::ReindexReport r = RunInterruptible([h] {
          std::lock_guard<std::mutex> lock(h->mutex());
          search::ReindexReport report = ValueOrThrow(h->session().Reindex({}));
          h->Changed();
          return report;
        });
        return ReindexDict(r);
      });
  AddImportMethods(c);
  AddQueryMethods(c);
  AddSqlMethods(c);
  AddEvalMethods(c);
}

}  // namespace mocapdb::python
