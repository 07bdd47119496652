// The text codec of PrepareOptions (PrepareOptionsKey and its inverse): see
// prepare_options_key.h for the format and its versions. Stateless, thread-safe.
#include "engine/prepare_options_key.h"

#include <algorithm>
#include <charconv>
#include <map>
#include <string>
#include <system_error>
#include <vector>

#include "engine/prepare.h"

namespace mocapdb::engine {
namespace {

constexpr char kKeyPlace[] = "prepare options key";
constexpr int kKeyVersion = 5;
// Fields added by version 2; a version 1 key lacks them and gets the values of PositionsPreset.
constexpr std::string_view kVersion2Fields[] = {"arm_weight", "center", "velocity_weight",
                                                "trajectory_weight"};
// Fields added by version 3; version 1 and 2 keys lack them and get their defaults.
constexpr std::string_view kVersion3Fields[] = {"canonical", "gaps", "rig_tables"};
// Fields added by version 4; older keys lack them and get the values that reproduce version 3.
constexpr std::string_view kVersion4Fields[] = {"keypoint_spacing", "clip_heading", "speed_weight",
                                                "hands_weight", "relation_weight"};
// Fields added by version 5; older keys lack them and get the values that reproduce version 4.
constexpr std::string_view kVersion5Fields[] = {"rotation_weight", "rotation_joints",
                                                "rotation_names", "rotation_frame"};

// ----- key text -----

std::string FormatDouble(double v) {
  char buf[64];
  const auto [end, ec] = std::to_chars(buf, buf + sizeof(buf), v);
  return ec == std::errc() ? std::string(buf, end) : std::string("nan");
}

bool IsEscaped(char c) {
  return c == '%' || c == ',' || c == ';' || c == '=' || static_cast<unsigned char>(c) < 0x20;
}

// Also escapes the separators of the rig_tables field, and '|' (configuration keys use it).
bool IsTableEscaped(char c) { return IsEscaped(c) || c == ':' || c == '+' || c == '|'; }

std::string EscapeName(std::string_view name, bool (*escaped)(char) = IsEscaped) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string out;
  for (char c : name) {
    if (escaped(c)) {
      const auto u = static_cast<unsigned char>(c);
      out += '%';
      out += kHex[u >> 4];
      out += kHex[u & 0xF];
    } else {
      out += c;
    }
  }
  return out;
}

int HexValue(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

Result<std::string> UnescapeName(std::string_view text) {
  std::string out;
  for (size_t i = 0; i < text.size(); ++i) {
    if (text[i] != '%') {
      out += text[i];
      continue;
    }
    const bool room = i + 2 < text.size();
    const int hi = room ? HexValue(text[i + 1]) : -1;
    const int lo = room ? HexValue(text[i + 2]) : -1;
    if (hi < 0 || lo < 0) {
      return Status::InvalidArgument(kKeyPlace,
                                     "bad escape in joint names '" + std::string(text) + "'");
    }
    out += static_cast<char>(hi * 16 + lo);
    i += 2;
  }
  return out;
}

Status BadValue(std::string_view field, std::string_view value) {
  return Status::InvalidArgument(
      kKeyPlace, "bad value '" + std::string(value) + "' for field '" + std::string(field) + "'");
}

std::vector<std::string_view> Split(std::string_view text, char sep) {
  std::vector<std::string_view> parts;
  size_t p = 0;
  while (p <= text.size()) {
    size_t e = text.find(sep, p);
    if (e == std::string_view::npos) e = text.size();
    parts.push_back(text.substr(p, e - p));
    p = e + 1;
  }
  return parts;
}

std::string RigTablesText(const std::vector<RigTable>& tables) {
  std::string out;
  for (size_t t = 0; t < tables.size(); ++t) {
    if (t > 0) out += ',';
    out += EscapeName(tables[t].rig, IsTableEscaped) + ':';
    bool first = true;
    for (int k = 0; k < kCanonicalJointCount; ++k) {
      if (tables[t].joints[k].empty()) continue;
      if (!first) out += '+';
      first = false;
      out += std::string(CanonicalJointName(static_cast<CanonicalJoint>(k))) + '+' +
             EscapeName(tables[t].joints[k], IsTableEscaped);
    }
  }
  return out;
}

Result<std::vector<RigTable>> ParseRigTablesText(std::string_view text) {
  std::vector<RigTable> tables;
  if (text.empty()) return tables;
  for (std::string_view item : Split(text, ',')) {
    const size_t colon = item.find(':');
    if (colon == std::string_view::npos) return BadValue("rig_tables", item);
    RigTable table;
    MOCAPDB_ASSIGN_OR_RETURN(table.rig, UnescapeName(item.substr(0, colon)));
    const std::string_view pairs = item.substr(colon + 1);
    if (!pairs.empty()) {
      const std::vector<std::string_view> parts = Split(pairs, '+');
      if (parts.size() % 2 != 0) return BadValue("rig_tables", item);
      for (size_t i = 0; i < parts.size(); i += 2) {
        Result<CanonicalJoint> joint = ParseCanonicalJoint(parts[i]);
        if (!joint.ok()) return BadValue("rig_tables", parts[i]);
        MOCAPDB_ASSIGN_OR_RETURN(table.joints[static_cast<int>(*joint)],
                                 UnescapeName(parts[i + 1]));
        if (table.joints[static_cast<int>(*joint)].empty()) return BadValue("rig_tables", item);
      }
    }
    tables.push_back(std::move(table));
  }
  return tables;
}

// A whole-field number of type T (double or int) by std::from_chars.
template <typename T>
Result<T> ParseNumber(std::string_view field, std::string_view value) {
  T v = 0;
  const auto [end, ec] = std::from_chars(value.data(), value.data() + value.size(), v);
  if (ec != std::errc() || end != value.data() + value.size() || value.empty()) {
    return BadValue(field, value);
  }
  return v;
}

Result<double> ParseDouble(std::string_view field, std::string_view value) {
  return ParseNumber<double>(field, value);
}

Result<int> ParseInt(std::string_view field, std::string_view value) {
  return ParseNumber<int>(field, value);
}

Result<bool> ParseBool(std::string_view field, std::string_view value) {
  if (value == "1") return true;
  if (value == "0") return false;
  return BadValue(field, value);
}

// Joint names joined by ',', each escaped (the `names` and `rotation_names` fields).
std::string NamesText(const std::vector<std::string>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i) {
    if (i > 0) out += ',';
    out += EscapeName(names[i]);
  }
  return out;
}

Result<std::vector<std::string>> ParseNamesText(const std::string& names) {
  std::vector<std::string> out;
  if (names.empty()) return out;
  size_t p = 0;
  while (p <= names.size()) {
    size_t e = names.find(',', p);
    if (e == std::string::npos) e = names.size();
    MOCAPDB_ASSIGN_OR_RETURN(std::string name,
                             UnescapeName(std::string_view(names).substr(p, e - p)));
    out.push_back(std::move(name));
    p = e + 1;
  }
  return out;
}

}  // namespace

std::string PrepareOptionsKey(const PrepareOptions& o) {
  const std::string names = NamesText(o.joints.names);
  const auto flag = [](bool b) { return b ? "1" : "0"; };
  // Version 2 text while the version 3 fields have their defaults (stored keys keep their text).
  // Version 3 text while the version 4 fields have their off values, likewise.
  // Version 4 text while the version 5 fields have their off values (rotation_weight 0 and the
  // other rotation fields at their defaults).
  const PrepareOptions defaults;
  const bool v5 = o.rotation_weight != 0 || o.rotation_joints != defaults.rotation_joints ||
                  o.rotation_frame != defaults.rotation_frame;
  const bool v4 = v5 || o.keypoints.spacing != KeypointSpacing::kDeviation || o.clip_heading ||
                  o.speed_weight != 0 || o.hands_weight != 0 || o.relation_weight != 0;
  const bool v3 = v4 || o.canonical || o.gaps != GapFill::kInterpolate || !o.rig_tables.empty();
  std::string key;
  key += "version=" + std::to_string(v5 ? 5 : v4 ? 4 : v3 ? 3 : 2);
  key += ";joints=" + std::string(JointGroupName(o.joints.group));
  key += ";names=" + names;
  key += std::string(";root_relative=") + flag(o.normalize.root_relative);
  key += std::string(";face_forward=") + flag(o.normalize.face_forward);
  key += std::string(";body_scale=") + flag(o.normalize.body_scale);
  key += ";resample_hz=" + FormatDouble(o.normalize.resample_hz);
  key += ";up_axis=" + std::to_string(o.normalize.up_axis);
  key += ";delta=" + FormatDouble(o.keypoints.delta);
  key += ";epsilon=" + FormatDouble(o.keypoints.epsilon);
  key += ";keep_fraction=" + FormatDouble(o.keypoints.keep_fraction);
  key += std::string(";literal_rule2=") + flag(o.keypoints.literal_rule2);
  key += ";feature=" + std::to_string(static_cast<int>(o.feature));
  key += ";width=" + std::to_string(o.width);
  key += ";arm_weight=" + FormatDouble(o.arm_weight);
  key += ";center=" + std::to_string(static_cast<int>(o.center));
  key += ";velocity_weight=" + FormatDouble(o.velocity_weight);
  key += ";trajectory_weight=" + FormatDouble(o.trajectory_weight);
  if (v3) {
    key += std::string(";canonical=") + flag(o.canonical);
    key += ";gaps=" + std::to_string(static_cast<int>(o.gaps));
    key += ";rig_tables=" + RigTablesText(o.rig_tables);
  }
  if (v4) {
    key += ";keypoint_spacing=" + std::to_string(static_cast<int>(o.keypoints.spacing));
    key += std::string(";clip_heading=") + flag(o.clip_heading);
    key += ";speed_weight=" + FormatDouble(o.speed_weight);
    key += ";hands_weight=" + FormatDouble(o.hands_weight);
    key += ";relation_weight=" + FormatDouble(o.relation_weight);
  }
  if (v5) {
    key += ";rotation_weight=" + FormatDouble(o.rotation_weight);
    key += ";rotation_joints=" + std::string(JointGroupName(o.rotation_joints.group));
    key += ";rotation_names=" + NamesText(o.rotation_joints.names);
    key += ";rotation_frame=" + std::to_string(static_cast<int>(o.rotation_frame));
  }
  return key;
}

Result<PrepareOptions> ParsePrepareOptionsKey(std::string_view key) {
  std::map<std::string, std::string, std::less<>> fields;
  size_t pos = 0;
  while (pos <= key.size()) {
    size_t end = key.find(';', pos);
    if (end == std::string_view::npos) end = key.size();
    const std::string_view item = key.substr(pos, end - pos);
    const size_t eq = item.find('=');
    if (eq == std::string_view::npos) {
      return Status::InvalidArgument(kKeyPlace,
                                     "expected field=value, found '" + std::string(item) + "'");
    }
    const std::string name(item.substr(0, eq));
    if (!fields.emplace(name, std::string(item.substr(eq + 1))).second) {
      return Status::InvalidArgument(kKeyPlace, "repeated field '" + name + "'");
    }
    pos = end + 1;
  }
  static constexpr std::string_view kVersion1Fields[] = {
      "version", "joints", "names",   "root_relative", "face_forward",  "body_scale", "resample_hz",
      "up_axis", "delta",  "epsilon", "keep_fraction", "literal_rule2", "feature",    "width"};
  const auto version_field = fields.find(std::string_view("version"));
  if (version_field == fields.end()) {
    return Status::InvalidArgument(kKeyPlace, "missing field 'version'");
  }
  MOCAPDB_ASSIGN_OR_RETURN(const int version, ParseInt("version", version_field->second));
  if (version < 1 || version > kKeyVersion) {
    return Status::InvalidArgument(kKeyPlace, "unsupported version " + std::to_string(version) +
                                                  " (this build reads 1 to " +
                                                  std::to_string(kKeyVersion) + ")");
  }
  std::vector<std::string_view> expected(std::begin(kVersion1Fields), std::end(kVersion1Fields));
  if (version >= 2)
    expected.insert(expected.end(), std::begin(kVersion2Fields), std::end(kVersion2Fields));
  if (version >= 3)
    expected.insert(expected.end(), std::begin(kVersion3Fields), std::end(kVersion3Fields));
  if (version >= 4)
    expected.insert(expected.end(), std::begin(kVersion4Fields), std::end(kVersion4Fields));
  if (version >= 5)
    expected.insert(expected.end(), std::begin(kVersion5Fields), std::end(kVersion5Fields));
  for (const auto& [name, value] : fields) {
    if (std::find(expected.begin(), expected.end(), name) == expected.end()) {
      return Status::InvalidArgument(kKeyPlace, "unknown field '" + name + "'");
    }
  }
  for (std::string_view name : expected) {
    if (fields.find(name) == fields.end()) {
      return Status::InvalidArgument(kKeyPlace, "missing field '" + std::string(name) + "'");
    }
  }
  const auto get = [&fields](std::string_view name) -> const std::string& {
    return fields.find(name)->second;
  };
  PrepareOptions o = PositionsPreset();
  Result<JointGroup> group = ParseJointGroup(get("joints"));
  if (!group.ok()) return BadValue("joints", get("joints"));
  o.joints.group = *group;
  MOCAPDB_ASSIGN_OR_RETURN(o.joints.names, ParseNamesText(get("names")));
  MOCAPDB_ASSIGN_OR_RETURN(o.normalize.root_relative,
                           ParseBool("root_relative", get("root_relative")));
  MOCAPDB_ASSIGN_OR_RETURN(o.normalize.face_forward,
                           ParseBool("face_forward", get("face_forward")));
  MOCAPDB_ASSIGN_OR_RETURN(o.normalize.body_scale, ParseBool("body_scale", get("body_scale")));
  MOCAPDB_ASSIGN_OR_RETURN(o.normalize.resample_hz, ParseDouble("resample_hz", get("resample_hz")));
  MOCAPDB_ASSIGN_OR_RETURN(o.normalize.up_axis, ParseInt("up_axis", get("up_axis")));
  MOCAPDB_ASSIGN_OR_RETURN(o.keypoints.delta, ParseDouble("delta", get("delta")));
  MOCAPDB_ASSIGN_OR_RETURN(o.keypoints.epsilon, ParseDouble("epsilon", get("epsilon")));
  MOCAPDB_ASSIGN_OR_RETURN(o.keypoints.keep_fraction,
                           ParseDouble("keep_fraction", get("keep_fraction")));
  MOCAPDB_ASSIGN_OR_RETURN(o.keypoints.literal_rule2,
                           ParseBool("literal_rule2", get("literal_rule2")));
  Result<FeatureKind> feature = ParseFeatureKind(get("feature"));
  if (!feature.ok() || get("feature").size() != 1) return BadValue("feature", get("feature"));
  o.feature = *feature;
  MOCAPDB_ASSIGN_OR_RETURN(o.width, ParseInt("width", get("width")));
  if (version >= 2) {
    MOCAPDB_ASSIGN_OR_RETURN(o.arm_weight, ParseDouble("arm_weight", get("arm_weight")));
    MOCAPDB_ASSIGN_OR_RETURN(const int center, ParseInt("center", get("center")));
    if (center < 0 || center > 2) return BadValue("center", get("center"));
    o.center = static_cast<CenterMode>(center);
    MOCAPDB_ASSIGN_OR_RETURN(o.velocity_weight,
                             ParseDouble("velocity_weight", get("velocity_weight")));
    MOCAPDB_ASSIGN_OR_RETURN(o.trajectory_weight,
                             ParseDouble("trajectory_weight", get("trajectory_weight")));
  }
  if (version >= 3) {
    MOCAPDB_ASSIGN_OR_RETURN(o.canonical, ParseBool("canonical", get("canonical")));
    MOCAPDB_ASSIGN_OR_RETURN(const int gaps, ParseInt("gaps", get("gaps")));
    if (gaps < 0 || gaps > 1) return BadValue("gaps", get("gaps"));
    o.gaps = static_cast<GapFill>(gaps);
    MOCAPDB_ASSIGN_OR_RETURN(o.rig_tables, ParseRigTablesText(get("rig_tables")));
  }
  if (version >= 4) {
    MOCAPDB_ASSIGN_OR_RETURN(const int spacing,
                             ParseInt("keypoint_spacing", get("keypoint_spacing")));
    if (spacing < 0 || spacing > 2) return BadValue("keypoint_spacing", get("keypoint_spacing"));
    o.keypoints.spacing = static_cast<KeypointSpacing>(spacing);
    MOCAPDB_ASSIGN_OR_RETURN(o.clip_heading, ParseBool("clip_heading", get("clip_heading")));
    MOCAPDB_ASSIGN_OR_RETURN(o.speed_weight, ParseDouble("speed_weight", get("speed_weight")));
    MOCAPDB_ASSIGN_OR_RETURN(o.hands_weight, ParseDouble("hands_weight", get("hands_weight")));
    MOCAPDB_ASSIGN_OR_RETURN(o.relation_weight,
                             ParseDouble("relation_weight", get("relation_weight")));
  }
  if (version >= 5) {
    MOCAPDB_ASSIGN_OR_RETURN(o.rotation_weight,
                             ParseDouble("rotation_weight", get("rotation_weight")));
    Result<JointGroup> rotation_group = ParseJointGroup(get("rotation_joints"));
    if (!rotation_group.ok()) return BadValue("rotation_joints", get("rotation_joints"));
    o.rotation_joints.group = *rotation_group;
    MOCAPDB_ASSIGN_OR_RETURN(o.rotation_joints.names, ParseNamesText(get("rotation_names")));
    MOCAPDB_ASSIGN_OR_RETURN(const int frame, ParseInt("rotation_frame", get("rotation_frame")));
    if (frame < 0 || frame > 2) return BadValue("rotation_frame", get("rotation_frame"));
    o.rotation_frame = static_cast<RotationFrame>(frame);
  }
  Status valid = ValidatePrepareOptions(o);
  if (!valid.ok()) return valid.WithContext(kKeyPlace);
  return o;
}

}  // namespace mocapdb::engine
