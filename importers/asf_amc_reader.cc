// The ASF/AMC reader: see asf_amc_reader.h. Both files are read line by line into whitespace
// tokens (no copies: string_view), numbers by std::from_chars. The forward kinematics runs in
// double precision with each bone's C and C^-1 computed once; results are stored as float.
#include "importers/asf_amc_reader.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <numbers>
#include <optional>
#include <string>
#include <unordered_map>

namespace mocapdb {
namespace {

using Tokens = std::vector<std::string_view>;

// At most this many kept values (channels and positions) per byte of AMC text, plus 10^6
// (CMU's 02_01.amc keeps 0.25).
constexpr double kValuesPerByte = 8.0;

struct Line {
  int number;  // 1-based
  Tokens tokens;
};

bool IsSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

// Non-blank lines without '#' comments, split into whitespace-separated tokens.
std::vector<Line> Tokenize(std::string_view text) {
  std::vector<Line> lines;
  int number = 0;
  while (!text.empty()) {
    ++number;
    const size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    text.remove_prefix(end == std::string_view::npos ? text.size() : end + 1);
    if (const size_t hash = line.find('#'); hash != std::string_view::npos) {
      line = line.substr(0, hash);
    }
    Line out{number, {}};
    size_t i = 0;
    while (i < line.size()) {
      while (i < line.size() && IsSpace(line[i])) ++i;
      const size_t start = i;
      while (i < line.size() && !IsSpace(line[i])) ++i;
      if (i > start) out.tokens.push_back(line.substr(start, i - start));
    }
    if (!out.tokens.empty()) lines.push_back(std::move(out));
  }
  return lines;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return out;
}

bool ParseDouble(std::string_view s, double* value) {
  if (!s.empty() && s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), *value);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(*value);
}

// Limits may be unbounded: "inf", "-inf".
bool ParseLimit(std::string_view s, double* value) {
  const std::string l = Lower(s);
  if (l == "inf" || l == "+inf") return *value = HUGE_VAL, true;
  if (l == "-inf") return *value = -HUGE_VAL, true;
  return ParseDouble(s, value);
}

std::string Place(std::string_view source, int line) {
  return std::string(source) + ":" + std::to_string(line);
}

std::optional<AsfDof> ParseDof(std::string_view token) {
  const std::string t = Lower(token);
  if (t == "rx") return AsfDof::kRx;
  if (t == "ry") return AsfDof::kRy;
  if (t == "rz") return AsfDof::kRz;
  if (t == "tx") return AsfDof::kTx;
  if (t == "ty") return AsfDof::kTy;
  if (t == "tz") return AsfDof::kTz;
  if (t == "l") return AsfDof::kL;
  return std::nullopt;
}

bool IsAxisOrder(std::string_view s) {
  std::string u(s);
  for (char& c : u) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  std::string sorted = u;
  std::sort(sorted.begin(), sorted.end());
  return sorted == "XYZ";
}

// Rotation about the axes in `order` ("XYZ"), angles in radians given per axis (x, y, z), the
// first letter applied first.
Eigen::Matrix3d AxisRotation(const std::array<double, 3>& radians, std::string_view order) {
  Eigen::Matrix3d r = Eigen::Matrix3d::Identity();
  for (char c : order) {
    const int a = (c == 'X' || c == 'x') ? 0 : (c == 'Y' || c == 'y') ? 1 : 2;
    r = Eigen::AngleAxisd(radians[a], Eigen::Vector3d::Unit(a)).toRotationMatrix() * r;
  }
  return r;
}

Status ParseNumbers(const Line& line, size_t first, size_t count, std::string_view source,
                    std::string_view what, double* out) {
  if (line.tokens.size() != first + count) {
    return Status::InvalidArgument(Place(source, line.number),
                                   std::string(what) + " needs " + std::to_string(count) +
                                       " numbers, found " +
                                       std::to_string(line.tokens.size() - first));
  }
  for (size_t i = 0; i < count; ++i) {
    if (!ParseDouble(line.tokens[first + i], &out[i])) {
      return Status::InvalidArgument(
          Place(source, line.number),
          "malformed number '" + std::string(line.tokens[first + i]) + "' in " + std::string(what));
    }
  }
  return Status::Ok();
}

Status ParseDofList(const Line& line, std::string_view source, std::vector<AsfDof>* dofs) {
  dofs->clear();
  for (size_t i = 1; i < line.tokens.size(); ++i) {
    const std::optional<AsfDof> dof = ParseDof(line.tokens[i]);
    if (!dof) {
      return Status::InvalidArgument(
          Place(source, line.number),
          "unknown dof '" + std::string(line.tokens[i]) + "' (expected rx ry rz tx ty tz l)");
    }
    if (std::find(dofs->begin(), dofs->end(), *dof) != dofs->end()) {
      return Status::InvalidArgument(Place(source, line.number),
                                     "repeated dof '" + std::string(line.tokens[i]) + "'");
    }
    if (*dof == AsfDof::kL) {
      return Status::NotSupported(Place(source, line.number),
                                  "the length dof 'l' is not supported (bones of fixed length "
                                  "only)");
    }
    dofs->push_back(*dof);
  }
  return Status::Ok();
}

struct RawBone {
  AsfBone bone;
  int line = 0;
  bool has_direction = false;
  bool has_length = false;
};

// Reads the limits that start on `lines[*i]` (after the keyword) and continue on following
// lines until dof_count pairs are read.
Status ParseLimits(const std::vector<Line>& lines, size_t* i, size_t dof_count,
                   std::string_view source, std::vector<std::pair<double, double>>* limits) {
  std::vector<double> values;
  std::vector<std::string> tokens;
  size_t k = *i;
  size_t first_token = 1;
  while (k < lines.size()) {
    for (size_t t = first_token; t < lines[k].tokens.size(); ++t) {
      std::string token(lines[k].tokens[t]);
      for (char& c : token) {
        if (c == '(' || c == ')') c = ' ';
      }
      size_t p = 0;
      while (p < token.size()) {
        while (p < token.size() && token[p] == ' ') ++p;
        const size_t s = p;
        while (p < token.size() && token[p] != ' ') ++p;
        if (p > s) {
          double v;
          if (!ParseLimit(std::string_view(token).substr(s, p - s), &v)) {
            return Status::InvalidArgument(Place(source, lines[k].number),
                                           "malformed limit '" + token.substr(s, p - s) + "'");
          }
          values.push_back(v);
        }
      }
    }
    if (values.size() >= 2 * dof_count) break;
    ++k;
    first_token = 0;
    if (k >= lines.size() || lines[k].tokens[0].empty() || lines[k].tokens[0][0] != '(') break;
  }
  if (values.size() != 2 * dof_count) {
    return Status::InvalidArgument(
        Place(source, lines[*i].number),
        std::to_string(values.size() / 2) + " limits for " + std::to_string(dof_count) + " dofs");
  }
  for (size_t d = 0; d < dof_count; ++d) limits->emplace_back(values[2 * d], values[2 * d + 1]);
  *i = std::min(k, lines.size() - 1);
  return Status::Ok();
}

}  // namespace

int AsfSkeleton::FindBone(std::string_view bone_name) const {
  for (size_t i = 0; i < bones.size(); ++i) {
    if (bones[i].name == bone_name) return static_cast<int>(i);
  }
  return -1;
}

Result<AsfSkeleton> ParseAsf(std::string_view text, std::string_view source_name) {
  const std::vector<Line> lines = Tokenize(text);
  AsfSkeleton asf;
  std::vector<RawBone> raw;
  std::vector<std::pair<int, std::vector<std::string_view>>> hierarchy;  // line, names
  bool has_root = false;
  bool has_bonedata = false;
  bool has_hierarchy = false;
  std::string section;
  RawBone* open_bone = nullptr;
  std::unordered_map<std::string_view, int> bone_index;  // views into `text`
  bool in_hierarchy_block = false;

  for (size_t i = 0; i < lines.size(); ++i) {
    const Line& line = lines[i];
    const std::string_view key = line.tokens[0];
    // Built only when an error needs it (one string per line would cost 10% of the parse).
    const auto place = [&] { return Place(source_name, line.number); };
    if (key[0] == ':') {
      if (open_bone != nullptr) {
        return Status::InvalidArgument(
            place(),
            "bone block opened at line " + std::to_string(open_bone->line) + " has no 'end'");
      }
      section = Lower(key);
      const std::string rest = line.tokens.size() > 1 ? std::string(line.tokens[1]) : std::string();
      if (section == ":version") {
        asf.version = rest;
      } else if (section == ":name") {
        asf.name = rest;
      } else if (section == ":root") {
        has_root = true;
      } else if (section == ":bonedata") {
        has_bonedata = true;
      } else if (section == ":hierarchy") {
        has_hierarchy = true;
      }
      continue;
    }
    const std::string k = Lower(key);
    if (section == ":units") {
      if (line.tokens.size() != 2) {
        return Status::InvalidArgument(place(), "expected '" + std::string(key) + " <value>'");
      }
      if (k == "angle") {
        const std::string v = Lower(line.tokens[1]);
        if (v != "deg" && v != "rad") {
          return Status::InvalidArgument(place(), "angle unit must be deg or rad, found '" +
                                                      std::string(line.tokens[1]) + "'");
        }
        asf.degrees = v == "deg";
      } else if (k == "mass" || k == "length") {
        double v = 0;
        MOCAPDB_RETURN_IF_ERROR(ParseNumbers(line, 1, 1, source_name, k, &v));
        if (v <= 0) return Status::InvalidArgument(place(), k + " unit must be positive");
        (k == "mass" ? asf.mass : asf.length) = v;
      }
    } else if (section == ":documentation") {
      std::string joined;
      for (std::string_view t : line.tokens) joined += (joined.empty() ? "" : " ") + std::string(t);
      asf.documentation += (asf.documentation.empty() ? "" : "\n") + joined;
    } else if (section == ":root") {
      if (k == "order") {
        MOCAPDB_RETURN_IF_ERROR(ParseDofList(line, source_name, &asf.root_order));
      } else if (k == "axis") {
        if (line.tokens.size() != 2 || !IsAxisOrder(line.tokens[1])) {
          return Status::InvalidArgument(place(), "root axis must be an order of XYZ");
        }
        asf.root_axis = std::string(line.tokens[1]);
      } else if (k == "position") {
        MOCAPDB_RETURN_IF_ERROR(
            ParseNumbers(line, 1, 3, source_name, "root position", asf.root_position.data()));
      } else if (k == "orientation") {
        MOCAPDB_RETURN_IF_ERROR(
            ParseNumbers(line, 1, 3, source_name, "root orientation", asf.root_orientation.data()));
      } else {
        return Status::InvalidArgument(place(), "unknown :root entry '" + std::string(key) + "'");
      }
    } else if (section == ":bonedata") {
      if (k == "begin") {
        if (open_bone != nullptr) {
          return Status::InvalidArgument(
              place(), "'begin' inside the bone block of line " + std::to_string(open_bone->line));
        }
        raw.emplace_back();
        open_bone = &raw.back();
        open_bone->line = line.number;
        continue;
      }
      if (open_bone == nullptr) {
        return Status::InvalidArgument(place(),
                                       "expected 'begin', found '" + std::string(key) + "'");
      }
      AsfBone& b = open_bone->bone;
      if (k == "end") {
        if (b.name.empty()) {
          return Status::InvalidArgument(Place(source_name, open_bone->line),
                                         "bone block has no name");
        }
        if (!open_bone->has_direction || !open_bone->has_length) {
          return Status::InvalidArgument(Place(source_name, open_bone->line),
                                         "bone '" + b.name + "' needs a direction and a length");
        }
        if (!b.limits.empty() && b.limits.size() != b.dofs.size()) {
          return Status::InvalidArgument(Place(source_name, open_bone->line),
                                         "bone '" + b.name + "' has " +
                                             std::to_string(b.limits.size()) + " limits for " +
                                             std::to_string(b.dofs.size()) + " dofs");
        }
        open_bone = nullptr;
      } else if (k == "id") {
        double v = 0;
        MOCAPDB_RETURN_IF_ERROR(ParseNumbers(line, 1, 1, source_name, "id", &v));
        b.id = static_cast<int>(v);
      } else if (k == "name") {
        if (line.tokens.size() != 2)
          return Status::InvalidArgument(place(), "expected 'name <bone>'");
        b.name = std::string(line.tokens[1]);
        if (!bone_index.emplace(line.tokens[1], static_cast<int>(raw.size()) - 1).second) {
          return Status::InvalidArgument(place(), "repeated bone name '" + b.name + "'");
        }
        if (Lower(b.name) == "root") {
          return Status::InvalidArgument(place(), "a bone may not be named 'root'");
        }
      } else if (k == "direction") {
        MOCAPDB_RETURN_IF_ERROR(
            ParseNumbers(line, 1, 3, source_name, "direction", b.direction.data()));
        const double norm =
            std::sqrt(b.direction[0] * b.direction[0] + b.direction[1] * b.direction[1] +
                      b.direction[2] * b.direction[2]);
        if (norm == 0) return Status::InvalidArgument(place(), "direction is zero");
        for (double& c : b.direction) c /= norm;
        open_bone->has_direction = true;
      } else if (k == "length") {
        MOCAPDB_RETURN_IF_ERROR(ParseNumbers(line, 1, 1, source_name, "length", &b.length));
        if (b.length < 0) return Status::InvalidArgument(place(), "length is negative");
        open_bone->has_length = true;
      } else if (k == "axis") {
        if (line.tokens.size() != 5 || !IsAxisOrder(line.tokens[4])) {
          return Status::InvalidArgument(place(), "expected 'axis <x> <y> <z> <order of XYZ>'");
        }
        Line numbers{line.number, Tokens(line.tokens.begin(), line.tokens.begin() + 4)};
        MOCAPDB_RETURN_IF_ERROR(ParseNumbers(numbers, 1, 3, source_name, "axis", b.axis.data()));
        b.axis_order = std::string(line.tokens[4]);
      } else if (k == "dof") {
        MOCAPDB_RETURN_IF_ERROR(ParseDofList(line, source_name, &b.dofs));
      } else if (k == "limits") {
        MOCAPDB_RETURN_IF_ERROR(ParseLimits(lines, &i, b.dofs.size(), source_name, &b.limits));
      }
      // Other entries (bodymass, cofmass, ...) carry nothing the motion needs: skipped.
    } else if (section == ":hierarchy") {
      if (k == "begin") {
        in_hierarchy_block = true;
      } else if (k == "end") {
        in_hierarchy_block = false;
      } else {
        if (!in_hierarchy_block) return Status::InvalidArgument(place(), "expected 'begin'");
        hierarchy.emplace_back(line.number, Tokens(line.tokens.begin(), line.tokens.end()));
      }
    } else if (section.empty()) {
      return Status::InvalidArgument(place(),
                                     "expected a ':' keyword, found '" + std::string(key) + "'");
    }
  }
  if (open_bone != nullptr) {
    return Status::InvalidArgument(Place(source_name, open_bone->line), "bone block has no 'end'");
  }
  const int last_line = lines.empty() ? 1 : lines.back().number;
  if (!has_root) return Status::InvalidArgument(Place(source_name, last_line), "no :root section");
  if (!has_bonedata || raw.empty()) {
    return Status::InvalidArgument(Place(source_name, last_line), "no bones (:bonedata)");
  }
  if (!has_hierarchy) {
    return Status::InvalidArgument(Place(source_name, last_line), "no :hierarchy section");
  }
  if (asf.root_order.empty()) {
    asf.root_order = {AsfDof::kTx, AsfDof::kTy, AsfDof::kTz, AsfDof::kRx, AsfDof::kRy, AsfDof::kRz};
  }

  // Parents from the hierarchy: -2 unknown, -1 root.
  std::vector<int> parent(raw.size(), -2);
  std::vector<std::vector<int>> children(raw.size() + 1);  // index raw.size() is the root
  auto find_raw = [&](std::string_view n) -> int {
    const auto it = bone_index.find(n);
    return it == bone_index.end() ? -1 : it->second;
  };
  for (const auto& [number, names] : hierarchy) {
    const bool is_root = Lower(names[0]) == "root";
    const int p = is_root ? -1 : find_raw(names[0]);
    if (!is_root && p < 0) {
      return Status::InvalidArgument(Place(source_name, number),
                                     "unknown bone '" + std::string(names[0]) + "'");
    }
    for (size_t c = 1; c < names.size(); ++c) {
      const int child = find_raw(names[c]);
      if (child < 0) {
        return Status::InvalidArgument(Place(source_name, number),
                                       "unknown bone '" + std::string(names[c]) + "'");
      }
      if (parent[child] != -2) {
        return Status::InvalidArgument(Place(source_name, number),
                                       "bone '" + std::string(names[c]) + "' has two parents");
      }
      parent[child] = p;
      children[p < 0 ? raw.size() : static_cast<size_t>(p)].push_back(child);
    }
  }
  // Depth-first from the root, children in listed order.
  std::vector<int> order;
  std::vector<int> new_index(raw.size(), -1);
  std::vector<std::pair<int, size_t>> stack = {{static_cast<int>(raw.size()), 0}};
  while (!stack.empty()) {
    auto& [node, next] = stack.back();
    if (next == children[node].size()) {
      stack.pop_back();
      continue;
    }
    const int child = children[node][next++];
    new_index[child] = static_cast<int>(order.size());
    order.push_back(child);
    stack.emplace_back(child, 0);
  }
  for (size_t j = 0; j < raw.size(); ++j) {
    if (new_index[j] < 0) {
      return Status::InvalidArgument(
          Place(source_name, raw[j].line),
          "bone '" + raw[j].bone.name + "' is not reached from the root in :hierarchy");
    }
  }
  for (int j : order) {
    AsfBone bone = std::move(raw[j].bone);
    bone.parent = parent[j] < 0 ? -1 : new_index[parent[j]];
    asf.bones.push_back(std::move(bone));
  }
  return asf;
}

Result<Motion> ParseAmc(std::string_view text, std::string_view source_name, const AsfSkeleton& asf,
                        const AmcOptions& options) {
  if (!(options.frame_rate_hz > 0) || !std::isfinite(options.frame_rate_hz)) {
    return Status::InvalidArgument(
        std::string(source_name),
        "frame rate must be positive, found " + std::to_string(options.frame_rate_hz));
  }
  const double unit = asf.metres_per_unit();
  const double deg_per_rad = 180.0 / std::numbers::pi;

  // The skeleton: root, then one joint per bone; each joint's channel offset.
  Motion motion;
  motion.source = std::string(source_name);
  motion.name = std::filesystem::path(std::string(source_name)).stem().string();
  motion.format = "asf/amc";
  motion.frame_rate_hz = options.frame_rate_hz;
  auto channel_of = [](AsfDof d) {
    switch (d) {
      case AsfDof::kRx:
        return ChannelType::kXRotation;
      case AsfDof::kRy:
        return ChannelType::kYRotation;
      case AsfDof::kRz:
        return ChannelType::kZRotation;
      case AsfDof::kTx:
        return ChannelType::kXPosition;
      case AsfDof::kTy:
        return ChannelType::kYPosition;
      default:
        return ChannelType::kZPosition;
    }
  };
  const size_t bones = asf.bones.size();
  std::vector<const std::vector<AsfDof>*> dofs_of(bones + 1);  // 0 root, 1 + b bones
  dofs_of[0] = &asf.root_order;
  {
    Joint root;
    root.name = "root";
    root.offset = {asf.root_position[0] * unit, asf.root_position[1] * unit,
                   asf.root_position[2] * unit};
    for (AsfDof d : asf.root_order) root.channels.push_back(channel_of(d));
    motion.skeleton.joints.push_back(std::move(root));
  }
  for (size_t b = 0; b < bones; ++b) {
    const AsfBone& bone = asf.bones[b];
    Joint joint;
    joint.name = bone.name;
    joint.parent = bone.parent < 0 ? 0 : bone.parent + 1;
    for (int a = 0; a < 3; ++a) joint.offset[a] = bone.direction[a] * bone.length * unit;
    for (AsfDof d : bone.dofs) joint.channels.push_back(channel_of(d));
    motion.skeleton.joints.push_back(std::move(joint));
    dofs_of[b + 1] = &bone.dofs;
  }
  std::vector<int> first_channel(bones + 1, 0);
  int channel_count = 0;
  for (size_t j = 0; j <= bones; ++j) {
    first_channel[j] = channel_count;
    channel_count += static_cast<int>(dofs_of[j]->size());
  }

  // The values.
  std::unordered_map<std::string_view, int> bone_index;
  for (size_t b = 0; b < bones; ++b) bone_index.emplace(asf.bones[b].name, static_cast<int>(b));
  // Values kept per frame (channels and positions): a bound on hostile input (a million frame
  // numbers and no bone lines would otherwise cost frames x joints memory).
  const double values_per_frame = channel_count + 3.0 * static_cast<double>(bones + 1);
  const std::vector<Line> lines = Tokenize(text);
  bool degrees = asf.degrees;
  long long last_frame_number = 0;
  int frames = 0;
  std::vector<char> seen(bones + 1, 0);
  for (const Line& line : lines) {
    const std::string_view key = line.tokens[0];
    // Built only when an error needs it (one string per line would cost 10% of the parse).
    const auto place = [&] { return Place(source_name, line.number); };
    if (key[0] == ':') {
      const std::string k = Lower(key);
      if (k == ":degrees") degrees = true;
      if (k == ":radians") degrees = false;
      continue;
    }
    if (line.tokens.size() == 1 &&
        std::all_of(key.begin(), key.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      long long number = 0;
      std::from_chars(key.data(), key.data() + key.size(), number);
      if (frames > 0 && number != last_frame_number + 1) {
        return Status::InvalidArgument(place(), "frame number " + std::string(key) + " after " +
                                                    std::to_string(last_frame_number));
      }
      last_frame_number = number;
      ++frames;
      if (frames * values_per_frame > kValuesPerByte * static_cast<double>(text.size()) + 1e6) {
        return Status::InvalidArgument(place(), std::to_string(frames) + " frames of " +
                                                    std::to_string(bones + 1) +
                                                    " joints are more than the text can sensibly "
                                                    "hold");
      }
      motion.channels.resize(static_cast<size_t>(frames) * channel_count, 0.0);
      std::fill(seen.begin(), seen.end(), 0);
      continue;
    }
    if (frames == 0) {
      return Status::InvalidArgument(place(), "bone values before the first frame number");
    }
    int j = -1;
    if (key == "root") {
      j = 0;
    } else if (const auto it = bone_index.find(key); it != bone_index.end()) {
      j = it->second + 1;
    }
    if (j < 0) return Status::InvalidArgument(place(), "unknown bone '" + std::string(key) + "'");
    if (seen[j]) {
      return Status::InvalidArgument(place(), "bone '" + std::string(key) + "' twice in frame " +
                                                  std::to_string(last_frame_number));
    }
    seen[j] = 1;
    const std::vector<AsfDof>& dofs = *dofs_of[j];
    if (line.tokens.size() - 1 != dofs.size()) {
      return Status::InvalidArgument(
          place(), "bone '" + std::string(key) + "' has " + std::to_string(line.tokens.size() - 1) +
                       " values, expected " + std::to_string(dofs.size()));
    }
    double* out =
        motion.channels.data() + static_cast<size_t>(frames - 1) * channel_count + first_channel[j];
    for (size_t d = 0; d < dofs.size(); ++d) {
      double v = 0;
      if (!ParseDouble(line.tokens[d + 1], &v)) {
        return Status::InvalidArgument(
            place(), "malformed number '" + std::string(line.tokens[d + 1]) + "'");
      }
      const bool rotation =
          dofs[d] == AsfDof::kRx || dofs[d] == AsfDof::kRy || dofs[d] == AsfDof::kRz;
      out[d] = rotation ? (degrees ? v : v * deg_per_rad) : v * unit;
    }
  }
  if (frames == 0) {
    return Status::InvalidArgument(Place(source_name, lines.empty() ? 1 : lines.back().number),
                                   "no frames");
  }
  motion.frame_count = frames;

  // Forward kinematics.
  const double rad_per_unit = asf.degrees ? std::numbers::pi / 180.0 : 1.0;
  auto scaled = [&](const std::array<double, 3>& a) {
    return std::array<double, 3>{a[0] * rad_per_unit, a[1] * rad_per_unit, a[2] * rad_per_unit};
  };
  std::vector<Eigen::Matrix3d> c(bones + 1), c_inv(bones + 1);
  c[0] = AxisRotation(scaled(asf.root_orientation), asf.root_axis);
  for (size_t b = 0; b < bones; ++b) {
    c[b + 1] = AxisRotation(scaled(asf.bones[b].axis), asf.bones[b].axis_order);
  }
  for (size_t j = 0; j <= bones; ++j) c_inv[j] = c[j].transpose();
  std::vector<Eigen::Vector3d> segment(bones + 1, Eigen::Vector3d::Zero());
  for (size_t b = 0; b < bones; ++b) {
    segment[b + 1] = Eigen::Vector3d(asf.bones[b].direction[0], asf.bones[b].direction[1],
                                     asf.bones[b].direction[2]) *
                     (asf.bones[b].length * unit);
  }
  motion.positions.resize(frames, static_cast<Eigen::Index>(3 * (bones + 1)));
  std::vector<Eigen::Matrix3d> world(bones + 1);
  std::vector<Eigen::Vector3d> end(bones + 1);
  for (int f = 0; f < frames; ++f) {
    const double* values = motion.channels.data() + static_cast<size_t>(f) * channel_count;
    for (size_t j = 0; j <= bones; ++j) {
      const std::vector<AsfDof>& dofs = *dofs_of[j];
      const double* v = values + first_channel[j];
      Eigen::Matrix3d m = Eigen::Matrix3d::Identity();
      Eigen::Vector3d t = Eigen::Vector3d::Zero();
      std::array<bool, 3> translated{false, false, false};
      for (size_t d = 0; d < dofs.size(); ++d) {
        switch (dofs[d]) {
          case AsfDof::kRx:
          case AsfDof::kRy:
          case AsfDof::kRz: {
            const int axis = static_cast<int>(dofs[d]) - static_cast<int>(AsfDof::kRx);
            m = Eigen::AngleAxisd(v[d] / deg_per_rad, Eigen::Vector3d::Unit(axis))
                    .toRotationMatrix() *
                m;
            break;
          }
          default: {
            const int axis = static_cast<int>(dofs[d]) - static_cast<int>(AsfDof::kTx);
            t[axis] = v[d];
            translated[axis] = true;
          }
        }
      }
      const Eigen::Matrix3d local = c[j] * m * c_inv[j];
      if (j == 0) {
        world[0] = local;
        for (int a = 0; a < 3; ++a) {
          end[0][a] = translated[a] ? t[a] : asf.root_position[a] * unit;
        }
      } else {
        const int p = motion.skeleton.joints[j].parent;
        const Eigen::Matrix3d& parent_world = world[p];
        world[j] = parent_world * local;
        end[j] = end[p] + parent_world * (c[j] * t) + world[j] * segment[j];
      }
      for (int a = 0; a < 3; ++a) {
        motion.positions(f, static_cast<Eigen::Index>(3 * j + a)) = static_cast<float>(end[j][a]);
      }
    }
  }
  return motion;
}

}  // namespace mocapdb
