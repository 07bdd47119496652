// Preparation flags -> engine::PrepareOptions: see prepare_flags.h.
#include "cli/prepare_flags.h"

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <utility>

#include "importers/motion_files.h"

namespace mocapdb::cli {
namespace {

Result<engine::RigTable> TableFromJson(const nlohmann::json& j, std::string_view source,
                                       const std::string& where) {
  const auto bad = [&](const std::string& fault) {
    return Status::InvalidArgument(source, where + fault);
  };
  if (!j.is_object()) return bad("expected an object {\"rig\": ..., \"joints\": {...}}");
  engine::RigTable table;
  const auto rig = j.find("rig");
  if (rig == j.end() || !rig->is_string() || rig->get<std::string>().empty()) {
    return bad("\"rig\" must be a non-empty string");
  }
  table.rig = rig->get<std::string>();
  const auto joints = j.find("joints");
  if (joints == j.end() || !joints->is_object()) {
    return bad("\"joints\" must be an object of canonical joint -> joint name");
  }
  for (const auto& [canonical, name] : joints->items()) {
    Result<engine::CanonicalJoint> k = engine::ParseCanonicalJoint(canonical);
    if (!k.ok()) return bad(std::string(k.status().message()));
    if (!name.is_string() || name.get<std::string>().empty()) {
      return bad("joint of '" + canonical + "' must be a non-empty string");
    }
    table.joints[static_cast<int>(*k)] = name.get<std::string>();
  }
  return table;
}

// A group name, or joint names separated by ','.
Result<engine::JointSelection> ParseSelection(std::string_view flag, const std::string& text) {
  engine::JointSelection selection;
  Result<engine::JointGroup> group = engine::ParseJointGroup(text);
  if (group.ok()) {
    selection.group = *group;
    return selection;
  }
  std::stringstream names(text);
  std::string name;
  while (std::getline(names, name, ',')) {
    if (!name.empty()) selection.names.push_back(name);
  }
  if (selection.names.empty()) {
    return Status::InvalidArgument(std::string(flag) + " " + text,
                                   "expected a group or a comma-separated list of joints");
  }
  return selection;
}

}  // namespace

Result<std::vector<engine::RigTable>> ParseJointMap(std::string_view json_text,
                                                    std::string_view source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text.begin(), json_text.end());
  } catch (const nlohmann::json::parse_error& e) {
    return Status::InvalidArgument(source, "not JSON at byte " + std::to_string(e.byte));
  }
  std::vector<engine::RigTable> tables;
  if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) {
      MOCAPDB_ASSIGN_OR_RETURN(engine::RigTable t,
                               TableFromJson(j[i], source, "table " + std::to_string(i) + ": "));
      tables.push_back(std::move(t));
    }
  } else {
    MOCAPDB_ASSIGN_OR_RETURN(engine::RigTable t, TableFromJson(j, source, ""));
    tables.push_back(std::move(t));
  }
  return tables;
}

Result<std::vector<engine::RigTable>> ReadJointMapFile(const std::filesystem::path& path) {
  MOCAPDB_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(path));
  return ParseJointMap(text, path.string());
}

Result<engine::PrepareOptions> ToPrepareOptions(const PrepareFlags& flags) {
  engine::PrepareOptions options;
  if (flags.preset == "paper") {
    options = engine::PaperPreset();
  } else if (flags.preset == "positions") {
    options = engine::PositionsPreset();
  } else if (!flags.preset.empty() && flags.preset != "default") {
    return Status::InvalidArgument("--preset " + flags.preset,
                                   "expected default, paper or positions");
  }
  if (!flags.joints.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(options.joints, ParseSelection("--joints", flags.joints));
  }
  if (!flags.rotation_joints.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(options.rotation_joints,
                             ParseSelection("--rotation-joints", flags.rotation_joints));
  }
  if (!flags.rotation_frame.empty()) {
    Result<engine::RotationFrame> frame = engine::ParseRotationFrame(flags.rotation_frame);
    if (!frame.ok()) {
      return Status::InvalidArgument("--rotation-frame " + flags.rotation_frame,
                                     "expected local, heading or trunk");
    }
    options.rotation_frame = *frame;
  }
  if (flags.world) options.normalize.root_relative = false;
  if (flags.face_forward) options.normalize.face_forward = true;
  if (flags.body_scale) options.normalize.body_scale = true;
  if (flags.resample_hz >= 0) options.normalize.resample_hz = flags.resample_hz;
  // Negative: not given. Anything else (NaN too) meets the engine's one rule.
  const bool keep_fraction_given = !(flags.keep_fraction < 0);
  if (keep_fraction_given) {
    Status valid = engine::ValidateKeepFraction(flags.keep_fraction);
    if (!valid.ok()) return valid.WithContext("--keep-fraction");
    options.keypoints.keep_fraction = flags.keep_fraction;
  }
  if (flags.delta >= 0 || flags.epsilon >= 0) {
    if (keep_fraction_given) {
      return Status::InvalidArgument("--keep-fraction",
                                     "give either a kept fraction or --delta/--epsilon, not both");
    }
    options.keypoints.keep_fraction = 0;
    if (flags.delta >= 0) options.keypoints.delta = flags.delta;
    if (flags.epsilon >= 0) options.keypoints.epsilon = flags.epsilon;
  }
  if (flags.literal_rule2) options.keypoints.literal_rule2 = true;
  if (flags.keypoint_spacing == "slots") {
    options.keypoints.spacing = engine::KeypointSpacing::kSlots;
  } else if (flags.keypoint_spacing == "even") {
    options.keypoints.spacing = engine::KeypointSpacing::kEven;
  } else if (flags.keypoint_spacing == "deviation") {
    options.keypoints.spacing = engine::KeypointSpacing::kDeviation;
  } else if (!flags.keypoint_spacing.empty()) {
    return Status::InvalidArgument("--keypoint-spacing " + flags.keypoint_spacing,
                                   "expected slots, even or deviation");
  }
  if (!flags.feature.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(options.feature, engine::ParseFeatureKind(flags.feature));
  }
  if (flags.width >= 0) {
    if (flags.width > 30) {
      return Status::InvalidArgument("--width " + std::to_string(flags.width),
                                     "expected 0 to 30 frames");
    }
    options.width = flags.width;
  }
  const std::pair<const char*, double> weights[] = {
      {"--arm-weight", flags.arm_weight},
      {"--velocity-weight", flags.velocity_weight},
      {"--trajectory-weight", flags.trajectory_weight},
      {"--speed-weight", flags.speed_weight},
      {"--hands-weight", flags.hands_weight},
      {"--relation-weight", flags.relation_weight},
      {"--rotation-weight", flags.rotation_weight}};
  for (const auto& [name, w] : weights) {
    if (!std::isfinite(w) || w > 1000) {
      return Status::InvalidArgument(std::string(name) + " " + std::to_string(w),
                                     "expected a weight from 0 to 1000");
    }
  }
  if (flags.arm_weight >= 0) options.arm_weight = flags.arm_weight;
  if (flags.center >= 0) options.center = static_cast<engine::CenterMode>(flags.center);
  if (flags.velocity_weight >= 0) options.velocity_weight = flags.velocity_weight;
  if (flags.trajectory_weight >= 0) options.trajectory_weight = flags.trajectory_weight;
  if (flags.clip_heading >= 0) options.clip_heading = flags.clip_heading == 1;
  if (flags.speed_weight >= 0) options.speed_weight = flags.speed_weight;
  if (flags.hands_weight >= 0) options.hands_weight = flags.hands_weight;
  if (flags.relation_weight >= 0) options.relation_weight = flags.relation_weight;
  if (flags.rotation_weight >= 0) options.rotation_weight = flags.rotation_weight;
  if (flags.canonical) options.canonical = true;
  if (!flags.gaps.empty()) {
    Result<engine::GapFill> gaps = engine::ParseGapFill(flags.gaps);
    if (!gaps.ok()) {
      return Status::InvalidArgument("--gaps " + flags.gaps, "expected interpolate or reject");
    }
    options.gaps = *gaps;
  }
  if (!flags.joint_map.empty()) {
    Result<std::vector<engine::RigTable>> tables = ReadJointMapFile(flags.joint_map);
    if (!tables.ok()) return tables.status().WithContext("--joint-map");
    options.rig_tables = std::move(tables).value();
    options.canonical = true;
  }
  MOCAPDB_RETURN_IF_ERROR(engine::ValidatePrepareOptions(options));
  return options;
}

}  // namespace mocapdb::cli
