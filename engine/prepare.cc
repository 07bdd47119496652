// engine::Prepare and the options key: see prepare.h.
#include "engine/prepare.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <map>
#include <string>
#include <system_error>

#include "engine/body_features.h"

namespace mocapdb::engine {
namespace {

// The factor body_scale applies to coordinates: Normalize divides every coordinate by the body's
// height, so the ratio of the first frame's norms after and before is 1 / height (1 for a zero
// first frame).
Result<float> BodyScaleUnit(const Skeleton& skeleton, const PoseMatrix& positions, double rate_hz,
                            int up_axis) {
  NormalizeOptions only_scale;
  only_scale.root_relative = false;
  only_scale.body_scale = true;
  only_scale.up_axis = up_axis;
  std::vector<int> all(static_cast<size_t>(skeleton.joint_count()));
  for (size_t j = 0; j < all.size(); ++j) all[j] = static_cast<int>(j);
  const PoseMatrix first = positions.topRows(1);
  MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix scaled, Normalize(skeleton, first, rate_hz, all, only_scale));
  const float before = first.norm();
  return before > 0 ? scaled.norm() / before : 1.0f;
}

constexpr char kPlace[] = "prepare";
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

// ----- validation -----

Status CheckFinite(const Skeleton& skeleton, const PoseMatrix& positions,
                   const std::vector<int>& joints) {
  for (Eigen::Index f = 0; f < positions.rows(); ++f) {
    for (int j : joints) {
      for (int a = 0; a < 3; ++a) {
        const float v = positions(f, 3 * j + a);
        if (std::isfinite(v)) continue;
        return Status::InvalidArgument(kPlace, "frame " + std::to_string(f) + ", joint " +
                                                   skeleton.joints[j].name + ": " +
                                                   (std::isnan(v) ? "NaN" : "inf"));
      }
    }
  }
  return Status::Ok();
}

FeatureSequence SequenceAt(FeatureMatrix rows, std::vector<int> frames, int source_frames,
                           double frame_rate_hz) {
  FeatureSequence seq;
  seq.features = std::move(rows);
  seq.frames = std::move(frames);
  seq.source_frames = source_frames;
  seq.frame_rate_hz = frame_rate_hz;
  ComputeNorms(&seq);
  return seq;
}

bool WeightOk(double w) { return std::isfinite(w) && w >= 0; }

// Appends the extension columns of `options` to the normalised `poses` (see PrepareOptions).
Result<PoseMatrix> Extend(const Skeleton& skeleton, const PoseMatrix& positions, double rate_hz,
                          const std::vector<int>& joints, const PrepareOptions& options,
                          PoseMatrix poses) {
  if (options.arm_weight != 1) {
    Result<std::vector<int>> arms = ResolveJoints(skeleton, JointSelection{JointGroup::kArms, {}});
    if (arms.ok()) {
      const float w = static_cast<float>(options.arm_weight);
      for (size_t k = 0; k < joints.size(); ++k) {
        if (std::binary_search(arms->begin(), arms->end(), joints[k])) {
          poses.middleCols(3 * static_cast<Eigen::Index>(k), 3) *= w;
        }
      }
    }
  }
  if (options.center == CenterMode::kMean) {
    poses.rowwise() -= poses.colwise().mean();
  } else if (options.center == CenterMode::kFirstFrame && poses.rows() > 0) {
    poses.rowwise() -= Eigen::RowVectorXf(poses.row(0));
  }
  const Eigen::Index frames = poses.rows();
  const Eigen::Index d = poses.cols();
  const Eigen::Index extra = (options.velocity_weight > 0 ? d : 0) +
                             (options.trajectory_weight > 0 ? 3 : 0) +
                             (options.speed_weight > 0 ? kEffectorSpeedColumns : 0) +
                             (options.hands_weight > 0 ? kHandsInBodyFrameColumns : 0) +
                             (options.relation_weight > 0 ? kBodyRelationColumns : 0);
  if (extra == 0) return poses;
  PoseMatrix out(frames, d + extra);
  out.leftCols(d) = poses;
  Eigen::Index col = d;
  if (options.velocity_weight > 0) {
    const float w = static_cast<float>(options.velocity_weight * rate_hz);
    auto v = out.middleCols(col, d);
    v.row(0).setZero();
    if (frames > 1) {
      v.bottomRows(frames - 1) = w * (poses.bottomRows(frames - 1) - poses.topRows(frames - 1));
      v.row(0) = v.row(1);
    }
    col += d;
  }
  if (options.trajectory_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(
        PoseMatrix root,
        RootVelocityInHeadingFrame(skeleton, positions, rate_hz, options.normalize.up_axis));
    float scale = static_cast<float>(options.trajectory_weight);
    if (options.normalize.body_scale) {
      MOCAPDB_ASSIGN_OR_RETURN(
          const float unit, BodyScaleUnit(skeleton, positions, rate_hz, options.normalize.up_axis));
      scale *= unit;
    }
    out.middleCols(col, 3) = scale * root;
    col += 3;
  }
  // The body-frame columns, in the positions' units (times 1 / height with body_scale).
  float unit = 1.0f;
  if (options.normalize.body_scale &&
      (options.speed_weight > 0 || options.hands_weight > 0 || options.relation_weight > 0)) {
    MOCAPDB_ASSIGN_OR_RETURN(
        unit, BodyScaleUnit(skeleton, positions, rate_hz, options.normalize.up_axis));
  }
  const int up = options.normalize.up_axis;
  if (options.speed_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix v, EffectorSpeeds(skeleton, positions, rate_hz, up));
    out.middleCols(col, v.cols()) = static_cast<float>(options.speed_weight) * unit * v;
    col += v.cols();
  }
  if (options.hands_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix v, HandsInBodyFrame(skeleton, positions, up));
    out.middleCols(col, v.cols()) = static_cast<float>(options.hands_weight) * unit * v;
    col += v.cols();
  }
  if (options.relation_weight > 0) {
    MOCAPDB_ASSIGN_OR_RETURN(PoseMatrix v, BodyRelations(skeleton, positions, up));
    out.middleCols(col, v.cols()) = static_cast<float>(options.relation_weight) * unit * v;
    col += v.cols();
  }
  return out;
}

// The rig without the joints `dead` (ascending): parents re-pointed to the nearest kept
// ancestor, positions without their columns, and `kept` the original index of each kept joint.
struct LiveRig {
  Skeleton skeleton;
  PoseMatrix positions;
  std::vector<int> kept;
};
LiveRig WithoutJoints(const Skeleton& skeleton, const PoseMatrix& positions,
                      const std::vector<int>& dead) {
  LiveRig out;
  std::vector<int> new_index(skeleton.joint_count(), -1);
  for (int j = 0, d = 0; j < skeleton.joint_count(); ++j) {
    if (d < static_cast<int>(dead.size()) && dead[d] == j) {
      ++d;
      continue;
    }
    new_index[j] = static_cast<int>(out.kept.size());
    out.kept.push_back(j);
  }
  for (int j : out.kept) {
    Joint joint = skeleton.joints[j];
    int parent = joint.parent;
    while (parent >= 0 && new_index[parent] < 0) parent = skeleton.joints[parent].parent;
    joint.parent = parent >= 0 ? new_index[parent] : -1;
    out.skeleton.joints.push_back(std::move(joint));
  }
  out.positions.resize(positions.rows(), 3 * static_cast<Eigen::Index>(out.kept.size()));
  for (size_t k = 0; k < out.kept.size(); ++k) {
    out.positions.middleCols(3 * k, 3) = positions.middleCols(3 * out.kept[k], 3);
  }
  return out;
}

}  // namespace

PrepareOptions PositionsPreset() {
  PrepareOptions o;
  o.joints = JointSelection{};
  o.normalize = NormalizeOptions{};
  o.normalize.root_relative = true;
  o.keypoints = KeypointOptions{};
  o.keypoints.keep_fraction = 0.5;
  o.keypoints.spacing = KeypointSpacing::kDeviation;
  o.feature = FeatureKind::kPositions;
  o.width = 0;
  o.arm_weight = 1;
  o.center = CenterMode::kNone;
  o.velocity_weight = 0;
  o.trajectory_weight = 0;
  o.clip_heading = false;
  o.speed_weight = 0;
  o.hands_weight = 0;
  o.relation_weight = 0;
  o.rotation_weight = 0;
  return o;
}

PrepareOptions PaperPreset() {
  PrepareOptions o;
  o.joints = JointSelection{};
  o.normalize.root_relative = false;
  o.normalize.face_forward = false;
  o.normalize.body_scale = false;
  o.normalize.resample_hz = 0;
  o.keypoints.delta = 1.0;
  o.keypoints.epsilon = 0.1;
  o.keypoints.keep_fraction = 0;
  o.keypoints.literal_rule2 = false;
  o.keypoints.spacing = KeypointSpacing::kDeviation;
  o.feature = FeatureKind::kPositions;
  o.width = 0;
  o.arm_weight = 1;
  o.center = CenterMode::kNone;
  o.velocity_weight = 0;
  o.trajectory_weight = 0;
  o.clip_heading = false;
  o.speed_weight = 0;
  o.hands_weight = 0;
  o.relation_weight = 0;
  o.rotation_weight = 0;
  return o;
}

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

Status ValidatePrepareOptions(const PrepareOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidateNormalizeOptions(options.normalize));
  MOCAPDB_RETURN_IF_ERROR(ValidateKeypointOptions(options.keypoints));
  const int kind = static_cast<int>(options.feature);
  if (kind < static_cast<int>(FeatureKind::kPositions) ||
      kind > static_cast<int>(FeatureKind::kBoth)) {
    return Status::InvalidArgument(kPlace, "unknown feature kind " + std::to_string(kind));
  }
  if (options.width < 0 || options.width > kMaxFeatureWidth) {
    return Status::InvalidArgument(kPlace, "width must be in 0.." +
                                               std::to_string(kMaxFeatureWidth) + ", not " +
                                               std::to_string(options.width));
  }
  const int gaps = static_cast<int>(options.gaps);
  if (gaps < 0 || gaps > 1) {
    return Status::InvalidArgument(kPlace, "unknown gap policy " + std::to_string(gaps));
  }
  const int center = static_cast<int>(options.center);
  if (center < 0 || center > 2) {
    return Status::InvalidArgument(kPlace, "unknown center mode " + std::to_string(center));
  }
  const int rotation_frame = static_cast<int>(options.rotation_frame);
  if (rotation_frame < 0 || rotation_frame > 2) {
    return Status::InvalidArgument(kPlace,
                                   "unknown rotation frame " + std::to_string(rotation_frame));
  }
  const std::pair<const char*, double> weights[] = {
      {"arm_weight", options.arm_weight},
      {"velocity_weight", options.velocity_weight},
      {"trajectory_weight", options.trajectory_weight},
      {"speed_weight", options.speed_weight},
      {"hands_weight", options.hands_weight},
      {"relation_weight", options.relation_weight},
      {"rotation_weight", options.rotation_weight}};
  for (const auto& [name, w] : weights) {
    if (!WeightOk(w)) {
      return Status::InvalidArgument(
          kPlace, std::string(name) + " must be finite and >= 0, not " + FormatDouble(w));
    }
  }
  return Status::Ok();
}

const FeatureSequence& SequenceFor(const Prepared& prepared, Measure measure) {
  return measure == Measure::kAltk ? prepared.features : prepared.poses;
}

Result<Prepared> Prepare(const Motion& motion, const PrepareOptions& options) {
  if (motion.positions.rows() != motion.frame_count) {
    return Status::InvalidArgument(
               kPlace, "positions have " + std::to_string(motion.positions.rows()) + " rows for " +
                           std::to_string(motion.frame_count) + " frames")
        .WithContext(motion.name);
  }
  Result<Prepared> out =
      Prepare(motion.skeleton, motion.positions, motion.channels, motion.frame_rate_hz, options);
  if (!out.ok() && !motion.name.empty()) return out.status().WithContext(motion.name);
  return out;
}

bool HasRotationColumns(const Skeleton& skeleton, const PrepareOptions& options) {
  if (options.rotation_weight <= 0 || options.canonical) return false;
  Result<std::vector<int>> joints = ResolveJoints(skeleton, options.rotation_joints);
  return joints.ok() && !RotatedJoints(skeleton, *joints).empty();
}

Result<Prepared> Prepare(const Skeleton& skeleton, const PoseMatrix& positions,
                         double frame_rate_hz, const PrepareOptions& options) {
  static const std::vector<double> kNoChannels;
  return Prepare(skeleton, positions, kNoChannels, frame_rate_hz, options);
}

Result<Prepared> Prepare(const Skeleton& rig_skeleton, const PoseMatrix& rig_positions,
                         const std::vector<double>& channels, double frame_rate_hz,
                         const PrepareOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidatePrepareOptions(options));
  if (rig_positions.cols() != 3 * rig_skeleton.joint_count()) {
    return Status::InvalidArgument(
        kPlace, "positions have " + std::to_string(rig_positions.cols()) +
                    " columns, the skeleton's " + std::to_string(rig_skeleton.joint_count()) +
                    " joints need " + std::to_string(3 * rig_skeleton.joint_count()));
  }
  // Dead joints (markers the capture never saw) are left out: see prepare.h.
  if (options.gaps == GapFill::kInterpolate && options.joints.names.empty() && !options.canonical) {
    const std::vector<int> dead = JointsWithoutValidFrame(rig_positions);
    if (!dead.empty()) {
      if (static_cast<int>(dead.size()) == rig_skeleton.joint_count()) {
        return Status::InvalidArgument(kPlace, "no joint has a valid frame (all " +
                                                   std::to_string(dead.size()) +
                                                   " joints are gaps in every frame)");
      }
      const LiveRig live = WithoutJoints(rig_skeleton, rig_positions, dead);
      const bool dead_channels = std::any_of(dead.begin(), dead.end(), [&](int j) {
        return !rig_skeleton.joints[j].channels.empty();
      });
      static const std::vector<double> kNoChannels;
      MOCAPDB_ASSIGN_OR_RETURN(
          Prepared out, Prepare(live.skeleton, live.positions,
                                dead_channels ? kNoChannels : channels, frame_rate_hz, options));
      for (int& j : out.joints) j = live.kept[j];
      for (int j : dead) out.left_out.push_back(rig_skeleton.joints[j].name);
      return out;
    }
  }
  // The canonical rig replaces the motion's own one before anything else looks at it.
  PoseMatrix canonical_positions;
  if (options.canonical) {
    Result<CanonicalMapping> mapping = MapToCanonical(rig_skeleton, options.rig_tables);
    if (!mapping.ok()) return mapping.status().WithContext(kPlace);
    canonical_positions = CanonicalPositions(rig_positions, *mapping);
  }
  const Skeleton& skeleton = options.canonical ? CanonicalSkeleton() : rig_skeleton;
  const PoseMatrix* input = options.canonical ? &canonical_positions : &rig_positions;
  const int joint_count = skeleton.joint_count();
  if (input->rows() == 0) return Status::InvalidArgument(kPlace, "the motion has 0 frames");
  if (!std::isfinite(frame_rate_hz) || frame_rate_hz <= 0) {
    return Status::InvalidArgument(
        kPlace, "frame rate must be positive, not " + std::to_string(frame_rate_hz) + " Hz");
  }
  MOCAPDB_DCHECK(input->cols() == 3 * joint_count, "Prepare: positions do not match");
  Prepared out;
  MOCAPDB_ASSIGN_OR_RETURN(out.joints, ResolveJoints(skeleton, options.joints));
  // The joints whose rotations are appended (none without channels or rotation channels).
  std::vector<int> rotated;
  if (options.rotation_weight > 0 && !options.canonical && !channels.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int> listed,
                             ResolveJoints(skeleton, options.rotation_joints));
    rotated = RotatedJoints(skeleton, listed);
  }

  // Every joint whose values reach the output: the selected ones and those normalisation uses.
  std::vector<int> used = out.joints;
  if (options.normalize.root_relative) used.push_back(FindPelvis(skeleton, *input));
  const bool heading_rotations =
      !rotated.empty() && options.rotation_frame == RotationFrame::kHeading;
  if (options.normalize.face_forward || options.trajectory_weight > 0 || heading_rotations) {
    if (options.trajectory_weight > 0) used.push_back(FindPelvis(skeleton, *input));
    for (const auto& [l, r] : {FindHipPair(skeleton), FindShoulderPair(skeleton)}) {
      if (l >= 0) used.push_back(l);
      if (r >= 0) used.push_back(r);
    }
  }
  if (options.clip_heading || options.speed_weight > 0 || options.hands_weight > 0 ||
      options.relation_weight > 0) {
    const std::vector<int> body = BodyFeatureJoints(skeleton);
    used.insert(used.end(), body.begin(), body.end());
    if (options.clip_heading) used.push_back(FindPelvis(skeleton, *input));
  }
  std::sort(used.begin(), used.end());
  used.erase(std::unique(used.begin(), used.end()), used.end());
  PoseMatrix filled;
  if (options.gaps == GapFill::kInterpolate && HasGaps(*input, used)) {
    filled = *input;
    Result<int> count = FillGaps(skeleton, used, &filled);
    if (!count.ok()) return count.status().WithContext(kPlace);
    input = &filled;
  }
  MOCAPDB_RETURN_IF_ERROR(CheckFinite(skeleton, *input, used));
  // The rotations, from the motion's own channels at its own rate (the heading from the
  // positions before clip_heading turns them, as the channels are).
  PoseMatrix rotations;
  if (!rotated.empty()) {
    Result<PoseMatrix> r = JointRotationColumns(skeleton, channels, *input, rotated,
                                                options.rotation_frame, options.normalize.up_axis);
    if (!r.ok()) return r.status().WithContext(kPlace);
    rotations = std::move(r).value();
    rotations *= static_cast<float>(options.rotation_weight);
  }
  PoseMatrix turned;
  if (options.clip_heading) {
    Result<PoseMatrix> r = ClipHeadingRotated(skeleton, *input, options.normalize.up_axis);
    if (!r.ok()) return r.status().WithContext(kPlace);
    turned = std::move(r).value();
    input = &turned;
  }
  const PoseMatrix& positions = *input;

  // Resample first (Normalize would do it too), so the extensions see the same frames.
  const double rate_hz =
      options.normalize.resample_hz > 0 ? options.normalize.resample_hz : frame_rate_hz;
  PoseMatrix resampled;
  const bool resample = rate_hz != frame_rate_hz;
  if (resample) resampled = Resampled(positions, frame_rate_hz, rate_hz);
  const PoseMatrix& src = resample ? resampled : positions;
  NormalizeOptions normalize = options.normalize;
  normalize.resample_hz = 0;
  Result<PoseMatrix> normalized = Normalize(skeleton, src, rate_hz, out.joints, normalize);
  if (!normalized.ok()) return normalized.status().WithContext(kPlace);
  Result<PoseMatrix> extended =
      Extend(skeleton, src, rate_hz, out.joints, options, std::move(normalized).value());
  if (!extended.ok()) return extended.status().WithContext(kPlace);
  PoseMatrix poses = std::move(extended).value();
  if (rotations.cols() > 0) {
    if (resample) rotations = Resampled(rotations, frame_rate_hz, rate_hz);
    PoseMatrix with(poses.rows(), poses.cols() + rotations.cols());
    with << poses, rotations;
    poses = std::move(with);
  }

  const int frames = static_cast<int>(poses.rows());
  std::vector<int> keypoints = SelectKeypoints(poses, options.keypoints);
  FeatureMatrix features = LocalFeatures(poses, keypoints, options.feature, options.width);
  out.features = SequenceAt(std::move(features), std::move(keypoints), frames, rate_hz);
  out.poses = MakeSequence(std::move(poses), rate_hz);
  return out;
}

}  // namespace mocapdb::engine
