// Labels from file names and sidecar files: see labels.h. The pattern is compiled into literal
// and field segments, then matched with leftmost-shortest fields and backtracking. nlohmann/json
// throws on malformed input; this file is the one place that catches it and turns it into a
// Status (house rule 9).
#include "importers/labels.h"

#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "importers/motion_files.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;

struct Segment {
  bool field = false;
  std::string text;  // the literal, or the field's key
};

std::string PatternPlace(std::string_view pattern) {
  return "label pattern '" + std::string(pattern) + "'";
}

Result<std::vector<Segment>> CompilePattern(std::string_view pattern) {
  const std::string place = PatternPlace(pattern);
  if (pattern.empty()) return Status::InvalidArgument(place, "the pattern is empty");
  std::vector<Segment> segments;
  std::set<std::string, std::less<>> keys;
  for (size_t i = 0; i < pattern.size(); ++i) {
    const char c = pattern[i];
    if (c == '}') {
      return Status::InvalidArgument(place, "unbalanced '}' at character " + std::to_string(i + 1));
    }
    if (c != '{') {
      if (segments.empty() || segments.back().field) segments.push_back(Segment{false, ""});
      segments.back().text.push_back(c);
      continue;
    }
    const size_t close = pattern.find_first_of("{}", i + 1);
    if (close == std::string_view::npos || pattern[close] == '{') {
      return Status::InvalidArgument(place, "unbalanced '{' at character " + std::to_string(i + 1));
    }
    const std::string key(pattern.substr(i + 1, close - i - 1));
    if (key.empty()) {
      return Status::InvalidArgument(place,
                                     "empty field '{}' at character " + std::to_string(i + 1));
    }
    if (!segments.empty() && segments.back().field) {
      return Status::InvalidArgument(place, "fields {" + segments.back().text + "} and {" + key +
                                                "} have no literal text between them");
    }
    if (!keys.insert(key).second) {
      return Status::InvalidArgument(place, "field {" + key + "} appears twice");
    }
    segments.push_back(Segment{true, key});
    i = close;
  }
  return segments;
}

// Matches segments[i..] against stem[pos..], filling `labels`; leftmost-shortest fields first.
bool MatchFrom(const std::vector<Segment>& segments, size_t i, std::string_view stem, size_t pos,
               Labels* labels) {
  if (i == segments.size()) return pos == stem.size();
  const Segment& s = segments[i];
  if (!s.field) {
    if (stem.substr(pos).substr(0, s.text.size()) != s.text) return false;
    return MatchFrom(segments, i + 1, stem, pos + s.text.size(), labels);
  }
  if (i + 1 == segments.size()) {
    if (pos >= stem.size()) return false;
    (*labels)[s.text] = std::string(stem.substr(pos));
    return true;
  }
  const std::string& next_literal = segments[i + 1].text;  // CompilePattern guarantees a literal
  for (size_t k = stem.find(next_literal, pos + 1); k != std::string_view::npos;
       k = stem.find(next_literal, k + 1)) {
    (*labels)[s.text] = std::string(stem.substr(pos, k - pos));
    if (MatchFrom(segments, i + 1, stem, k, labels)) return true;
  }
  labels->erase(s.text);
  return false;
}

// A key safe to use in a file name ("content", "style_2"); others never name a label list.
bool IsPlainKey(std::string_view key) {
  if (key.empty()) return false;
  for (char c : key) {
    const bool ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') ||
                    c == '_' || c == '-';
    if (!ok) return false;
  }
  return true;
}

// cfg/<key>_label.txt in `folder` or up to two folders above it; empty path when none.
fs::path FindLabelList(const fs::path& folder, const std::string& key) {
  std::error_code ec;
  fs::path dir = fs::absolute(folder.empty() ? fs::path(".") : folder, ec).lexically_normal();
  if (ec) return {};
  if (!dir.has_filename()) dir = dir.parent_path();  // "a/b/" -> "a/b"
  for (int up = 0; up <= 2; ++up) {
    const fs::path candidate = dir / "cfg" / (key + "_label.txt");
    if (fs::is_regular_file(candidate, ec)) return candidate;
    if (dir == dir.root_path()) break;
    dir = dir.parent_path();
  }
  return {};
}

Result<std::vector<std::string>> ReadLines(const fs::path& path) {
  MOCAPDB_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(path));
  std::vector<std::string> lines;
  size_t start = 0;
  while (start < text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string line = text.substr(start, end - start);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    lines.push_back(std::move(line));
    start = end + 1;
  }
  return lines;
}

bool EndsWith(std::string_view s, std::string_view suffix) {
  return s.size() >= suffix.size() && s.substr(s.size() - suffix.size()) == suffix;
}

}  // namespace

Result<Labels> LabelsFromPattern(std::string_view pattern, std::string_view stem) {
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<Segment> segments, CompilePattern(pattern));
  Labels labels;
  if (!MatchFrom(segments, 0, stem, 0, &labels)) {
    return Status::InvalidArgument(PatternPlace(pattern),
                                   "does not match the file name '" + std::string(stem) + "'");
  }
  return labels;
}

Result<std::optional<SidecarLabels>> ReadSidecarLabels(const fs::path& motion_path,
                                                       const Labels& known) {
  fs::path sidecar = motion_path;
  sidecar.replace_extension(".json");
  std::error_code ec;
  if (!fs::exists(sidecar, ec)) return std::optional<SidecarLabels>();
  const std::string place = sidecar.string();
  MOCAPDB_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(sidecar));

  nlohmann::json doc;
  try {
    doc = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    return Status::InvalidArgument(place, std::string("malformed JSON: ") + e.what());
  }
  if (!doc.is_object()) {
    return Status::InvalidArgument(place,
                                   std::string("expected a JSON object, found ") + doc.type_name());
  }

  SidecarLabels out;
  std::map<std::string, std::pair<fs::path, std::vector<std::string>>> lists;  // by key
  for (const auto& [key, value] : doc.items()) {
    std::string resolved;
    std::string origin;  // for warnings: where the value came from
    if (value.is_string()) {
      resolved = value.get<std::string>();
    } else if (value.is_number_integer()) {
      if (value.is_number_unsigned() ? false : value.get<std::int64_t>() < 0) {
        return Status::InvalidArgument(
            place, "'" + key + "' index " + value.dump() + " is out of range (negative)");
      }
      const std::uint64_t index = value.get<std::uint64_t>();
      auto cached = lists.find(key);
      if (cached == lists.end()) {
        fs::path list_path =
            IsPlainKey(key) ? FindLabelList(sidecar.parent_path(), key) : fs::path();
        std::vector<std::string> lines;
        if (!list_path.empty()) {
          MOCAPDB_ASSIGN_OR_RETURN(lines, ReadLines(list_path));
        }
        cached = lists.emplace(key, std::make_pair(list_path, std::move(lines))).first;
      }
      const auto& [list_path, lines] = cached->second;
      if (list_path.empty()) {
        resolved = value.dump();
        out.warnings.push_back(place + ": no label list cfg/" + key + "_label.txt found; '" + key +
                               "' kept as " + resolved);
      } else if (index >= lines.size()) {
        return Status::InvalidArgument(
            place, "'" + key + "' index " + value.dump() + " is out of range: " +
                       list_path.string() + " has " + std::to_string(lines.size()) + " lines");
      } else {
        resolved = lines[index];
        origin = " (line " + std::to_string(index + 1) + " of " + list_path.string() + ")";
        const auto k = known.find(key);
        if (k != known.end() && (resolved == k->second || EndsWith(resolved, "_" + k->second))) {
          resolved = k->second;
        }
      }
    } else {
      out.warnings.push_back(place + ": '" + key + "' ignored: a " + value.type_name() +
                             " is neither a label nor a label index");
      continue;
    }
    const auto k = known.find(key);
    if (k != known.end() && k->second != resolved) {
      out.warnings.push_back(place + ": '" + key + "' is '" + resolved + "'" + origin +
                             " but the file name says '" + k->second +
                             "'; using the sidecar's value");
    }
    out.labels[key] = std::move(resolved);
  }
  return std::optional<SidecarLabels>(std::move(out));
}

}  // namespace mocapdb
