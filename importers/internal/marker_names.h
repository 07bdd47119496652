// File: importers/internal/marker_names.h
//
// Marker names as the marker readers (C3D, TRC) store them: unique and never empty. Private to
// importers/; header-only (importers/CMakeLists.txt compiles importers/*.cc only).
#ifndef MOCAPDB_IMPORTERS_INTERNAL_MARKER_NAMES_H_
#define MOCAPDB_IMPORTERS_INTERNAL_MARKER_NAMES_H_

#include <set>
#include <string>
#include <utility>
#include <vector>

namespace mocapdb::internal {

// `trimmed` names (each reader trims by its format's rules) made unique: "marker_N" (1-based)
// for an empty one, "_2", "_3", ... appended to repeats.
inline std::vector<std::string> UniqueMarkerNames(std::vector<std::string> trimmed) {
  std::vector<std::string> names;
  std::set<std::string> taken;
  for (size_t i = 0; i < trimmed.size(); ++i) {
    std::string base = std::move(trimmed[i]);
    if (base.empty()) base = "marker_" + std::to_string(i + 1);
    std::string name = base;
    for (int k = 2; taken.count(name) > 0; ++k) name = base + "_" + std::to_string(k);
    taken.insert(name);
    names.push_back(std::move(name));
  }
  return names;
}

}  // namespace mocapdb::internal

#endif  // MOCAPDB_IMPORTERS_INTERNAL_MARKER_NAMES_H_
