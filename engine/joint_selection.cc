// Joint groups from joint names, and the pelvis: see joint_selection.h for the naming rules.
#include "engine/joint_selection.h"

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <string>

namespace mocapdb::engine {
namespace {

enum class Part { kNotBody, kPelvis, kTrunk, kArm, kLeg };
enum class Side { kNone, kLeft, kRight };

struct Classified {
  Part part = Part::kNotBody;
  Side side = Side::kNone;
  bool matched = false;  // the name itself matched a part word (not inherited)
};

constexpr std::array<std::string_view, 12> kLegWords = {"leg",  "thigh", "knee",  "shin",
                                                        "calf", "ankle", "foot",  "toe",
                                                        "heel", "femur", "tibia", "fibula"};
constexpr std::array<std::string_view, 17> kArmWords = {
    "arm",   "shoulder", "collar", "clavicle", "elbow", "wrist",   "hand",   "finger", "thumb",
    "index", "middle",   "ring",   "pinky",    "palm",  "humerus", "radius", "ulna"};
constexpr std::array<std::string_view, 11> kTrunkWords = {
    "spine", "chest", "back", "thorax", "torso", "abdomen", "neck", "head", "jaw", "eye", "nose"};

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

template <size_t N>
bool ContainsAny(std::string_view s, const std::array<std::string_view, N>& words) {
  return std::any_of(words.begin(), words.end(),
                     [s](std::string_view w) { return s.find(w) != std::string_view::npos; });
}

bool StartsWithLimbWord(std::string_view lower) {
  auto starts = [lower](std::string_view w) { return lower.substr(0, w.size()) == w; };
  return starts("hip") || std::any_of(kLegWords.begin(), kLegWords.end(), starts) ||
         std::any_of(kArmWords.begin(), kArmWords.end(), starts);
}

bool IsSeparator(char c) { return c == '_' || c == '.' || c == '-' || c == ' '; }

// Splits a (prefix-free) name into a side and the rest, lower-cased.
std::pair<Side, std::string> SplitSide(std::string_view original) {
  std::string lower = Lower(original);
  auto starts = [&](std::string_view p) { return lower.rfind(p, 0) == 0; };
  auto ends = [&](std::string_view p) {
    return lower.size() > p.size() && lower.compare(lower.size() - p.size(), p.size(), p) == 0;
  };
  if (starts("left")) return {Side::kLeft, lower.substr(4)};
  if (starts("right")) return {Side::kRight, lower.substr(5)};
  for (std::string_view suffix : {"left", "right"}) {
    if (ends(suffix) && IsSeparator(lower[lower.size() - suffix.size() - 1])) {
      return {suffix == "left" ? Side::kLeft : Side::kRight,
              lower.substr(0, lower.size() - suffix.size() - 1)};
    }
  }
  if (lower.size() > 2) {
    const char last = lower.back();
    if ((last == 'l' || last == 'r') && IsSeparator(lower[lower.size() - 2])) {
      return {last == 'l' ? Side::kLeft : Side::kRight, lower.substr(0, lower.size() - 2)};
    }
    const char first = lower.front();
    if ((first == 'l' || first == 'r') && IsSeparator(lower[1])) {
      return {first == 'l' ? Side::kLeft : Side::kRight, lower.substr(2)};
    }
    // A single side letter glued to a limb word: "LHipJoint", "LThumb", "lhand", "lfemur". The
    // rest must start with the limb word, so that "lowerback" or "LowerLeg" keep no side.
    if ((first == 'l' || first == 'r') && StartsWithLimbWord(std::string_view(lower).substr(1))) {
      return {first == 'l' ? Side::kLeft : Side::kRight, lower.substr(1)};
    }
  }
  return {Side::kNone, lower};
}

Classified ClassifyName(std::string_view name) {
  const size_t colon = name.find_last_of(":|");
  if (colon != std::string_view::npos) name.remove_prefix(colon + 1);
  Classified c;
  if (name.empty()) return c;
  auto [side, rest] = SplitSide(name);
  c.side = side;
  c.matched = true;
  if (rest.find("armature") != std::string::npos) rest.clear();  // Blender's root, not an arm
  const bool hip = rest.find("hip") != std::string::npos;
  if (ContainsAny(rest, kLegWords) || (hip && side != Side::kNone)) {
    c.part = Part::kLeg;
  } else if (ContainsAny(rest, kArmWords)) {
    c.part = Part::kArm;
  } else if (hip || rest.find("pelvis") != std::string::npos) {
    c.part = Part::kPelvis;
  } else if (ContainsAny(rest, kTrunkWords)) {
    c.part = Part::kTrunk;
  } else {
    c.matched = false;
  }
  return c;
}

// Part and side of every joint. Unmatched names inherit from their parent; an unmatched root is
// not body when a child of it is the pelvis (Bandai's joint_Root above Hips), else it is the
// pelvis itself (the ASF "root").
std::vector<Classified> ClassifyAll(const Skeleton& skeleton) {
  const int n = skeleton.joint_count();
  std::vector<Classified> out(n);
  for (int j = 0; j < n; ++j) {
    // End Sites are named "<parent>_End": they take their parent's part below.
    if (!skeleton.joints[j].end_site) out[j] = ClassifyName(skeleton.joints[j].name);
  }
  for (int j = 0; j < n; ++j) {
    const Joint& joint = skeleton.joints[j];
    if (out[j].matched) continue;
    if (joint.parent >= 0 && joint.parent < j) {
      const Classified& p = out[joint.parent];
      out[j].part = p.part == Part::kPelvis ? Part::kTrunk : p.part;  // below the pelvis: trunk
      if (out[j].side == Side::kNone) out[j].side = p.side;
      continue;
    }
    bool pelvis_below = false;
    for (int k = j + 1; k < n; ++k) {
      pelvis_below |= skeleton.joints[k].parent == j && out[k].part == Part::kPelvis;
    }
    out[j].part = pelvis_below || joint.end_site ? Part::kNotBody : Part::kPelvis;
  }
  return out;
}

bool InGroup(JointGroup group, const Joint& joint, const Classified& c) {
  if (joint.end_site) return false;
  switch (group) {
    case JointGroup::kAll:
      return true;
    case JointGroup::kFullBody:
      return c.part != Part::kNotBody;
    case JointGroup::kUpperBody:
      return c.part == Part::kTrunk || c.part == Part::kArm;
    case JointGroup::kLowerBody:
      return c.part == Part::kPelvis || c.part == Part::kLeg;
    case JointGroup::kArms:
      return c.part == Part::kArm;
    case JointGroup::kLegs:
      return c.part == Part::kLeg;
  }
  return false;
}

std::string RigSummary(const Skeleton& skeleton) {
  constexpr int kShown = 4;
  std::string out = "rig (";
  for (int j = 0; j < std::min(kShown, skeleton.joint_count()); ++j) {
    if (j > 0) out += ", ";
    out += skeleton.joints[j].name;
  }
  if (skeleton.joint_count() > kShown) out += ", ...";
  out += "; " + std::to_string(skeleton.joint_count()) + " joints)";
  return out;
}

std::pair<int, int> FindPair(const Skeleton& skeleton, Part part) {
  const std::vector<Classified> parts = ClassifyAll(skeleton);
  int left = -1;
  int right = -1;
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const Joint& joint = skeleton.joints[j];
    if (joint.end_site || parts[j].part != part) continue;
    const auto& o = joint.offset;
    if (o[0] == 0 && o[1] == 0 && o[2] == 0) continue;  // coincides with its parent
    if (parts[j].side == Side::kLeft && left < 0) left = j;
    if (parts[j].side == Side::kRight && right < 0) right = j;
  }
  return {left, right};
}

}  // namespace

std::string_view JointGroupName(JointGroup group) {
  switch (group) {
    case JointGroup::kAll:
      return "all";
    case JointGroup::kFullBody:
      return "full";
    case JointGroup::kUpperBody:
      return "upper";
    case JointGroup::kLowerBody:
      return "lower";
    case JointGroup::kArms:
      return "arms";
    case JointGroup::kLegs:
      return "legs";
  }
  return "?";
}

Result<JointGroup> ParseJointGroup(std::string_view name) {
  const std::string lower = Lower(name);
  if (lower == "all") return JointGroup::kAll;
  if (lower == "full" || lower == "fullbody") return JointGroup::kFullBody;
  if (lower == "upper" || lower == "upperbody") return JointGroup::kUpperBody;
  if (lower == "lower" || lower == "lowerbody") return JointGroup::kLowerBody;
  if (lower == "arms" || lower == "arm") return JointGroup::kArms;
  if (lower == "legs" || lower == "leg") return JointGroup::kLegs;
  return Status::InvalidArgument("joint group", "unknown group '" + std::string(name) +
                                                    "' (expected all, full, upper, lower, arms "
                                                    "or legs)");
}

Result<std::vector<int>> ResolveJoints(const Skeleton& skeleton, const JointSelection& selection) {
  std::vector<int> out;
  if (!selection.names.empty()) {
    for (const std::string& name : selection.names) {
      int j = skeleton.FindJoint(name);
      if (j < 0) {
        const std::string lower = Lower(name);
        for (int k = 0; k < skeleton.joint_count() && j < 0; ++k) {
          if (Lower(skeleton.joints[k].name) == lower) j = k;
        }
      }
      if (j < 0) {
        return Status::NotFound("joint selection",
                                "no joint named '" + name + "' in a skeleton of " +
                                    std::to_string(skeleton.joint_count()) + " joints");
      }
      out.push_back(j);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }
  const std::vector<Classified> parts = ClassifyAll(skeleton);
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    if (InGroup(selection.group, skeleton.joints[j], parts[j])) out.push_back(j);
  }
  if (out.empty()) {
    return Status::NotFound("joint selection", "no " +
                                                   std::string(JointGroupName(selection.group)) +
                                                   " joints in " + RigSummary(skeleton));
  }
  return out;
}

int FindPelvis(const Skeleton& skeleton, const PoseMatrix& positions) {
  if (skeleton.joint_count() == 0) return -1;
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    const Joint& joint = skeleton.joints[j];
    if (joint.end_site) continue;
    const Classified c = ClassifyName(joint.name);
    if (c.matched && c.part == Part::kPelvis) return j;
  }
  if (positions.cols() == 3 * skeleton.joint_count() && positions.rows() > 1) {
    for (int j = 0; j < skeleton.joint_count(); ++j) {
      const auto first = positions.row(0).segment<3>(3 * j);
      for (Eigen::Index f = 1; f < positions.rows(); ++f) {
        if (positions.row(f).segment<3>(3 * j) != first) return j;
      }
    }
  }
  for (int j = 0; j < skeleton.joint_count(); ++j) {
    if (!skeleton.joints[j].end_site) return j;
  }
  return 0;
}

std::pair<int, int> FindHipPair(const Skeleton& skeleton) { return FindPair(skeleton, Part::kLeg); }

std::pair<int, int> FindShoulderPair(const Skeleton& skeleton) {
  return FindPair(skeleton, Part::kArm);
}

}  // namespace mocapdb::engine
