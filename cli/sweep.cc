// `eval --sweep FILE`: see sweep.h.
#include "cli/sweep.h"

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>
#include <variant>

#include "importers/motion_files.h"

namespace mocapdb::cli {
namespace {

// A number >= 0 (double), an integer in [lo, hi], a string or a boolean field of PrepareFlags.
struct NonNegative {
  double PrepareFlags::*field;
};
struct IntRange {
  int PrepareFlags::*field;
  int lo, hi;
  bool boolean_too;  // clip_heading: true/false for 1/0
};
struct Text {
  std::string PrepareFlags::*field;
  bool number_too;  // feature: 7, 8, 9
};
struct Flag {
  bool PrepareFlags::*field;
};
using Field = std::variant<NonNegative, IntRange, Text, Flag>;

const std::vector<std::pair<std::string, Field>>& Fields() {
  static const std::vector<std::pair<std::string, Field>> fields = {
      {"preset", Text{&PrepareFlags::preset, false}},
      {"joints", Text{&PrepareFlags::joints, false}},
      {"world", Flag{&PrepareFlags::world}},
      {"face_forward", Flag{&PrepareFlags::face_forward}},
      {"body_scale", Flag{&PrepareFlags::body_scale}},
      {"resample", NonNegative{&PrepareFlags::resample_hz}},
      {"keep_fraction", NonNegative{&PrepareFlags::keep_fraction}},
      {"delta", NonNegative{&PrepareFlags::delta}},
      {"epsilon", NonNegative{&PrepareFlags::epsilon}},
      {"literal_rule2", Flag{&PrepareFlags::literal_rule2}},
      {"keypoint_spacing", Text{&PrepareFlags::keypoint_spacing, false}},
      {"feature", Text{&PrepareFlags::feature, true}},
      {"width", IntRange{&PrepareFlags::width, 0, 30, false}},
      {"arm_weight", NonNegative{&PrepareFlags::arm_weight}},
      {"center", IntRange{&PrepareFlags::center, 0, 2, false}},
      {"velocity_weight", NonNegative{&PrepareFlags::velocity_weight}},
      {"trajectory_weight", NonNegative{&PrepareFlags::trajectory_weight}},
      {"clip_heading", IntRange{&PrepareFlags::clip_heading, 0, 1, true}},
      {"speed_weight", NonNegative{&PrepareFlags::speed_weight}},
      {"hands_weight", NonNegative{&PrepareFlags::hands_weight}},
      {"relation_weight", NonNegative{&PrepareFlags::relation_weight}},
      {"rotation_weight", NonNegative{&PrepareFlags::rotation_weight}},
      {"rotation_joints", Text{&PrepareFlags::rotation_joints, false}},
      {"rotation_frame", Text{&PrepareFlags::rotation_frame, false}},
      {"canonical", Flag{&PrepareFlags::canonical}},
      {"gaps", Text{&PrepareFlags::gaps, false}},
      {"joint_map", Text{&PrepareFlags::joint_map, false}},
  };
  return fields;
}

// Sets one field from `value`; the fault text ("expected ...") on a bad value.
Result<bool> Set(const Field& field, const nlohmann::json& value, PrepareFlags* flags) {
  if (const auto* f = std::get_if<NonNegative>(&field)) {
    if (!value.is_number() || !(value.get<double>() >= 0) || !std::isfinite(value.get<double>())) {
      return Status::InvalidArgument("", "expected a number >= 0");
    }
    flags->*(f->field) = value.get<double>();
  } else if (const auto* f = std::get_if<IntRange>(&field)) {
    if (f->boolean_too && value.is_boolean()) {
      flags->*(f->field) = value.get<bool>() ? 1 : 0;
    } else if (!value.is_number_integer() || value.get<int64_t>() < f->lo ||
               value.get<int64_t>() > f->hi) {
      return Status::InvalidArgument("", "expected an integer from " + std::to_string(f->lo) +
                                             " to " + std::to_string(f->hi) +
                                             (f->boolean_too ? " or a boolean" : ""));
    } else {
      flags->*(f->field) = static_cast<int>(value.get<int64_t>());
    }
  } else if (const auto* f = std::get_if<Text>(&field)) {
    if (f->number_too && value.is_number_integer()) {
      flags->*(f->field) = std::to_string(value.get<int64_t>());
    } else if (!value.is_string()) {
      return Status::InvalidArgument(
          "", f->number_too ? "expected a string or a number" : "expected a string");
    } else {
      flags->*(f->field) = value.get<std::string>();
    }
  } else if (const auto* f = std::get_if<Flag>(&field)) {
    if (!value.is_boolean()) return Status::InvalidArgument("", "expected true or false");
    flags->*(f->field) = value.get<bool>();
  }
  return true;
}

}  // namespace

Result<std::vector<SweepEntry>> ParseSweep(std::string_view json_text, std::string_view source,
                                           const PrepareFlags& base) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text.begin(), json_text.end());
  } catch (const nlohmann::json::parse_error& e) {
    return Status::InvalidArgument(source, "not JSON at byte " + std::to_string(e.byte));
  }
  if (!j.is_array() || j.empty()) {
    return Status::InvalidArgument(
        source,
        "expected a non-empty JSON array of configurations, e.g. [{\"name\": \"arm5\", "
        "\"arm_weight\": 5}]");
  }
  std::vector<SweepEntry> out;
  std::set<std::string> names;
  for (size_t i = 0; i < j.size(); ++i) {
    std::string where = "configuration " + std::to_string(i + 1);
    const nlohmann::json& entry = j[i];
    if (!entry.is_object()) {
      return Status::InvalidArgument(source, where + ": expected an object");
    }
    const auto name = entry.find("name");
    if (name == entry.end() || !name->is_string() || name->get<std::string>().empty()) {
      return Status::InvalidArgument(source, where + ": \"name\" must be a non-empty string");
    }
    SweepEntry e;
    e.name = name->get<std::string>();
    where += " (" + e.name + ")";
    if (!names.insert(e.name).second) {
      return Status::InvalidArgument(source, where + ": the name is used twice");
    }
    e.json = entry.dump();
    e.flags = base;
    for (const auto& [written, value] : entry.items()) {
      if (written == "name") continue;
      std::string key = written;
      for (char& c : key) c = c == '-' ? '_' : c;
      const auto& fields = Fields();
      const auto field =
          std::find_if(fields.begin(), fields.end(), [&](const auto& f) { return f.first == key; });
      if (field == fields.end()) {
        return Status::InvalidArgument(source, where + ": unknown key \"" + written + "\"");
      }
      Result<bool> set = Set(field->second, value, &e.flags);
      if (!set.ok()) {
        return Status::InvalidArgument(source, where + ": \"" + written + "\": " + value.dump() +
                                                   ": " + std::string(set.status().message()));
      }
    }
    Result<engine::PrepareOptions> options = ToPrepareOptions(e.flags);
    if (!options.ok()) return options.status().WithContext(std::string(source) + ": " + where);
    e.options = std::move(options).value();
    out.push_back(std::move(e));
  }
  return out;
}

Result<std::vector<SweepEntry>> ReadSweepFile(const std::filesystem::path& path,
                                              const PrepareFlags& base) {
  MOCAPDB_ASSIGN_OR_RETURN(std::string text, ReadFileBytes(path));
  return ParseSweep(text, path.string(), base);
}

}  // namespace mocapdb::cli
