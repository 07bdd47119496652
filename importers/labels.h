// File: importers/labels.h
//
// Labels (metadata key/value pairs) for a motion from two sources: its file name, matched
// against a pattern such as "{dataset}_{content}_{style}_{take}", and a sidecar NAME.json beside
// the motion file (the Bandai Namco layout: {"content": 6, "style": 11}, indices into
// cfg/content_label.txt and cfg/style_label.txt). Stateless and thread-safe.
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(Labels labels, LabelsFromPattern(pattern, path.stem().string()));
//   MOCAPDB_ASSIGN_OR_RETURN(auto sidecar, ReadSidecarLabels(path, labels));
//   if (sidecar) for (auto& [k, v] : sidecar->labels) labels[k] = v;
#ifndef MOCAPDB_IMPORTERS_LABELS_H_
#define MOCAPDB_IMPORTERS_LABELS_H_

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Labels from a file stem and a pattern of literal text and {key} fields, e.g.
// "{dataset}_{content}_{style}_{take}" on "dataset-1_walk-back_sad_001" gives dataset=dataset-1,
// content=walk-back, style=sad, take=001. A field matches a non-empty run of the stem up to the
// next occurrence of the literal that follows it (the shortest such run; longer ones are tried
// only when the rest would not match); a field at the end takes the rest of the stem. The whole
// stem must be matched. A pattern without fields matches only the identical stem (no labels).
// InvalidArgument naming the pattern and the stem when it does not match; naming the pattern
// when it is malformed: empty, '{' or '}' unbalanced or nested, an empty key "{}", two fields
// with no literal between them, a repeated key.
// Cost: O(stem length * fields) in the usual case; backtracking is bounded by the field count.
Result<Labels> LabelsFromPattern(std::string_view pattern, std::string_view stem);

struct SidecarLabels {
  Labels labels;                      // only the sidecar's keys, resolved (see below)
  std::vector<std::string> warnings;  // human-readable notes, e.g. a disagreement with `known`
};

// Reads NAME.json beside the motion file (the motion path with its extension replaced by
// ".json"); nullopt when there is none. The JSON must be an object:
//  - a string value is a label as it is;
//  - an integer value is a 0-based line index into the label list "cfg/<key>_label.txt", looked
//    for in the motion's folder, then one and two folders above it (the first found is used);
//    when no list is found the integer is kept as its decimal text;
//  - other value types (float, bool, null, array, object) are skipped with a warning.
// Lines of label lists are often prefixed by the dataset name ("dataset-1_bow"): when `known`
// has a label for the same key and the line equals it or ends with "_" + it, the known value is
// used ("bow"). When a resolved value disagrees with `known`, the sidecar's value is used and a
// warning says so. Keys absent from `known` take the list line as it is.
// InvalidArgument naming the sidecar (or the label list) and the fault on malformed JSON (with
// the parser's byte position), a non-object, a negative index or one past the list's end.
// IOError when a file exists but cannot be read. Cost: reads the sidecar and at most one list
// per integer key.
Result<std::optional<SidecarLabels>> ReadSidecarLabels(const std::filesystem::path& motion_path,
                                                       const Labels& known);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_LABELS_H_
