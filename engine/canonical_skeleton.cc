// The canonical skeleton and the rig name tables: see canonical_skeleton.h.
#include "engine/canonical_skeleton.h"

#include <algorithm>
#include <cctype>

namespace mocapdb::engine {
namespace {

constexpr char kPlace[] = "canonical skeleton";

constexpr std::string_view kNames[kCanonicalJointCount] = {
    "pelvis",        "spine",      "chest",       "neck",           "head",
    "left_shoulder", "left_elbow", "left_wrist",  "right_shoulder", "right_elbow",
    "right_wrist",   "left_hip",   "left_knee",   "left_ankle",     "left_toe",
    "right_hip",     "right_knee", "right_ankle", "right_toe"};

// Parent of each canonical joint (-1 for the pelvis).
constexpr int kParents[kCanonicalJointCount] = {-1, 0, 1,  2,  3,  2, 5,  6,  2, 8,
                                                9,  0, 11, 12, 13, 0, 15, 16, 17};

// Nominal adult rest offsets from the parent, metres, Y up, facing +Z, left at +X.
constexpr double kOffsets[kCanonicalJointCount][3] = {
    {0, 0.95, 0},      {0, 0.12, 0},     {0, 0.16, 0},   {0, 0.18, 0},    {0, 0.10, 0},
    {0.18, 0.0, 0},    {0.28, 0.0, 0},   {0.25, 0.0, 0}, {-0.18, 0.0, 0}, {-0.28, 0.0, 0},
    {-0.25, 0.0, 0},   {0.09, -0.07, 0}, {0, -0.42, 0},  {0, -0.41, 0},   {0, -0.07, 0.12},
    {-0.09, -0.07, 0}, {0, -0.42, 0},    {0, -0.41, 0},  {0, -0.07, 0.12}};

// A table from the centre names (pelvis .. head) and per-side names {left, right} of shoulder,
// elbow, wrist, hip, knee, ankle, toe.
RigTable MakeTable(std::string rig, const std::array<std::string, 5>& centre,
                   const std::array<std::array<std::string, 2>, 7>& sides) {
  RigTable t;
  t.rig = std::move(rig);
  for (int k = 0; k < 5; ++k) t.joints[k] = centre[k];
  // Arms occupy 5..10 as left s/e/w then right s/e/w; legs 11..18 as left h/k/a/t, right h/k/a/t.
  for (int s = 0; s < 2; ++s) {
    for (int k = 0; k < 3; ++k) t.joints[5 + 3 * s + k] = sides[k][s];
    for (int k = 0; k < 4; ++k) t.joints[11 + 4 * s + k] = sides[3 + k][s];
  }
  return t;
}

// Both sides of `word` with a suffix ("Hand" -> Hand_L, Hand_R).
std::array<std::string, 2> Suffixed(const std::string& word, const std::string& left,
                                    const std::string& right) {
  return {word + left, word + right};
}
std::array<std::string, 2> Prefixed(const std::string& left, const std::string& right,
                                    const std::string& word) {
  return {left + word, right + word};
}

std::vector<RigTable> BuildTables() {
  std::vector<RigTable> t;
  t.push_back(MakeTable("bandai-namco", {"Hips", "Spine", "Chest", "Neck", "Head"},
                        {Suffixed("UpperArm", "_L", "_R"), Suffixed("LowerArm", "_L", "_R"),
                         Suffixed("Hand", "_L", "_R"), Suffixed("UpperLeg", "_L", "_R"),
                         Suffixed("LowerLeg", "_L", "_R"), Suffixed("Foot", "_L", "_R"),
                         Suffixed("Toes", "_L", "_R")}));
  t.push_back(MakeTable("cmu-bvh", {"Hips", "Chest", "Chest2", "Neck", "Head"},
                        {Prefixed("Left", "Right", "Shoulder"), Prefixed("Left", "Right", "Elbow"),
                         Prefixed("Left", "Right", "Wrist"), Prefixed("Left", "Right", "Hip"),
                         Prefixed("Left", "Right", "Knee"), Prefixed("Left", "Right", "Ankle"),
                         Prefixed("Left", "Right", "Toe")}));
  // Each ASF joint sits at the end of its bone: name the bone that ends at the canonical joint.
  t.push_back(MakeTable(
      "cmu-asf", {"root", "lowerback", "thorax", "lowerneck", "upperneck"},
      {Prefixed("l", "r", "clavicle"), Prefixed("l", "r", "humerus"), Prefixed("l", "r", "radius"),
       Prefixed("l", "r", "hipjoint"), Prefixed("l", "r", "femur"), Prefixed("l", "r", "tibia"),
       Prefixed("l", "r", "foot")}));
  const auto humanik = [](const std::string& p) {
    return MakeTable(
        p.empty() ? "humanik" : "mixamo",
        {p + "Hips", p + "Spine", p + "Spine2", p + "Neck", p + "Head"},
        {Prefixed(p + "Left", p + "Right", "Arm"), Prefixed(p + "Left", p + "Right", "ForeArm"),
         Prefixed(p + "Left", p + "Right", "Hand"), Prefixed(p + "Left", p + "Right", "UpLeg"),
         Prefixed(p + "Left", p + "Right", "Leg"), Prefixed(p + "Left", p + "Right", "Foot"),
         Prefixed(p + "Left", p + "Right", "ToeBase")});
  };
  t.push_back(humanik("mixamorig:"));
  t.push_back(humanik(""));
  t.push_back(MakeTable("kinect", {"SpineBase", "SpineMid", "SpineShoulder", "Neck", "Head"},
                        {Suffixed("Shoulder", "Left", "Right"), Suffixed("Elbow", "Left", "Right"),
                         Suffixed("Wrist", "Left", "Right"), Suffixed("Hip", "Left", "Right"),
                         Suffixed("Knee", "Left", "Right"), Suffixed("Ankle", "Left", "Right"),
                         Suffixed("Foot", "Left", "Right")}));
  // Issue 19, the studio rigs of FBX and glTF files; after the older tables, so that a skeleton
  // they already mapped keeps its table (ties go to the earlier one).
  t.push_back(MakeTable(
      "unreal", {"pelvis", "spine_01", "spine_03", "neck_01", "head"},
      {Suffixed("upperarm", "_l", "_r"), Suffixed("lowerarm", "_l", "_r"),
       Suffixed("hand", "_l", "_r"), Suffixed("thigh", "_l", "_r"), Suffixed("calf", "_l", "_r"),
       Suffixed("foot", "_l", "_r"), Suffixed("ball", "_l", "_r")}));
  t.push_back(MakeTable("rokoko", {"Hips", "Spine1", "Spine4", "Neck", "Head"},
                        {Prefixed("Left", "Right", "Arm"), Prefixed("Left", "Right", "ForeArm"),
                         Prefixed("Left", "Right", "Hand"), Prefixed("Left", "Right", "Thigh"),
                         Prefixed("Left", "Right", "Shin"), Prefixed("Left", "Right", "Foot"),
                         Prefixed("Left", "Right", "Toe")}));
  t.push_back(MakeTable(
      "blender-rigify", {"spine", "spine.001", "spine.003", "spine.004", "spine.006"},
      {Suffixed("upper_arm", ".L", ".R"), Suffixed("forearm", ".L", ".R"),
       Suffixed("hand", ".L", ".R"), Suffixed("thigh", ".L", ".R"), Suffixed("shin", ".L", ".R"),
       Suffixed("foot", ".L", ".R"), Suffixed("toe", ".L", ".R")}));
  return t;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view WithoutNamespace(std::string_view s) {
  const size_t p = s.find_last_of(":|");
  return p == std::string_view::npos ? s : s.substr(p + 1);
}

// Match quality of a table name against the skeleton: 2 exact, 1 loose, 0 none; `*index` the joint.
int FindName(const Skeleton& skeleton, const std::vector<std::string>& lower_names,
             const std::vector<std::string>& lower_bare, std::string_view name, int* index) {
  if (name.empty()) return 0;
  const int exact = skeleton.FindJoint(name);
  if (exact >= 0) {
    *index = exact;
    return 2;
  }
  const std::string lower = Lower(name);
  const std::string bare = Lower(WithoutNamespace(name));
  for (const std::vector<std::string>* names : {&lower_names, &lower_bare}) {
    const std::string& wanted = names == &lower_names ? lower : bare;
    for (int j = 0; j < skeleton.joint_count(); ++j) {
      if (!skeleton.joints[j].end_site && (*names)[j] == wanted) {
        *index = j;
        return 1;
      }
    }
  }
  return 0;
}

}  // namespace

std::string_view CanonicalJointName(CanonicalJoint joint) {
  return kNames[static_cast<int>(joint)];
}

Result<CanonicalJoint> ParseCanonicalJoint(std::string_view name) {
  for (int k = 0; k < kCanonicalJointCount; ++k) {
    if (kNames[k] == name) return static_cast<CanonicalJoint>(k);
  }
  std::string all;
  for (int k = 0; k < kCanonicalJointCount; ++k) {
    if (k > 0) all += ", ";
    all += kNames[k];
  }
  return Status::InvalidArgument(
      kPlace, "unknown canonical joint '" + std::string(name) + "' (expected " + all + ")");
}

const std::vector<RigTable>& BuiltInRigTables() {
  static const std::vector<RigTable> tables = BuildTables();
  return tables;
}

std::vector<RigTable> MergedRigTables(const std::vector<RigTable>& extra) {
  std::vector<RigTable> builtin = BuiltInRigTables();
  std::vector<RigTable> out;
  for (const RigTable& e : extra) {
    auto same = std::find_if(builtin.begin(), builtin.end(),
                             [&e](const RigTable& b) { return b.rig == e.rig; });
    if (same == builtin.end()) {
      out.push_back(e);
      continue;
    }
    for (int k = 0; k < kCanonicalJointCount; ++k) {
      if (!e.joints[k].empty()) same->joints[k] = e.joints[k];
    }
  }
  out.insert(out.end(), builtin.begin(), builtin.end());
  return out;
}

CanonicalMapping DetectRig(const Skeleton& skeleton, const std::vector<RigTable>& extra) {
  std::vector<std::string> lower_names;
  std::vector<std::string> lower_bare;
  for (const Joint& j : skeleton.joints) {
    lower_names.push_back(Lower(j.name));
    lower_bare.push_back(Lower(WithoutNamespace(j.name)));
  }
  CanonicalMapping best;
  best.joints.fill(-1);
  int best_mapped = 0;
  int best_exact = 0;
  for (const RigTable& table : MergedRigTables(extra)) {
    CanonicalMapping m;
    m.rig = table.rig;
    m.joints.fill(-1);
    int mapped = 0;
    int exact = 0;
    for (int k = 0; k < kCanonicalJointCount; ++k) {
      int index = -1;
      const int quality = FindName(skeleton, lower_names, lower_bare, table.joints[k], &index);
      if (quality == 0) continue;
      m.joints[k] = index;
      ++mapped;
      if (quality == 2) ++exact;
    }
    if (mapped > best_mapped || (mapped == best_mapped && mapped > 0 && exact > best_exact)) {
      best = std::move(m);
      best_mapped = mapped;
      best_exact = exact;
    }
  }
  for (int k = 0; k < kCanonicalJointCount; ++k) {
    if (best.joints[k] < 0) best.missing.push_back(static_cast<CanonicalJoint>(k));
  }
  return best;
}

Result<CanonicalMapping> MapToCanonical(const Skeleton& skeleton,
                                        const std::vector<RigTable>& extra) {
  CanonicalMapping m = DetectRig(skeleton, extra);
  if (m.complete()) return m;
  if (m.rig.empty()) {
    std::string first;
    for (int j = 0; j < std::min(skeleton.joint_count(), 4); ++j) {
      first += (j > 0 ? ", " : "") + skeleton.joints[j].name;
    }
    if (skeleton.joint_count() > 4) first += ", ...";
    return Status::NotFound(kPlace, "no rig table matches this skeleton (joints " + first + ")");
  }
  std::string missing;
  for (size_t i = 0; i < m.missing.size(); ++i) {
    missing += (i > 0 ? ", " : "") + std::string(CanonicalJointName(m.missing[i]));
  }
  return Status::NotFound(
      kPlace, "rig '" + m.rig + "' maps " +
                  std::to_string(kCanonicalJointCount - static_cast<int>(m.missing.size())) +
                  " of " + std::to_string(kCanonicalJointCount) +
                  " canonical joints; missing: " + missing);
}

const Skeleton& CanonicalSkeleton() {
  static const Skeleton skeleton = [] {
    Skeleton s;
    for (int k = 0; k < kCanonicalJointCount; ++k) {
      Joint j;
      j.name = std::string(kNames[k]);
      j.parent = kParents[k];
      j.offset = {kOffsets[k][0], kOffsets[k][1], kOffsets[k][2]};
      s.joints.push_back(std::move(j));
    }
    return s;
  }();
  return skeleton;
}

PoseMatrix CanonicalPositions(const PoseMatrix& positions, const CanonicalMapping& mapping) {
  MOCAPDB_DCHECK(mapping.complete(), "CanonicalPositions needs a complete mapping");
  PoseMatrix out(positions.rows(), 3 * kCanonicalJointCount);
  for (int k = 0; k < kCanonicalJointCount; ++k) {
    const int j = mapping.joints[k];
    MOCAPDB_DCHECK(j >= 0 && 3 * j + 2 < positions.cols(), "canonical joint index out of range");
    out.middleCols(3 * k, 3) = positions.middleCols(3 * j, 3);
  }
  return out;
}

Result<Motion> ToCanonicalMotion(const Motion& motion, const std::vector<RigTable>& extra) {
  if (motion.positions.cols() != 3 * motion.skeleton.joint_count()) {
    return Status::InvalidArgument(
               kPlace, "positions have " + std::to_string(motion.positions.cols()) +
                           " columns for " + std::to_string(motion.skeleton.joint_count()) +
                           " joints")
        .WithContext(motion.name);
  }
  Result<CanonicalMapping> mapping = MapToCanonical(motion.skeleton, extra);
  if (!mapping.ok()) return mapping.status().WithContext(motion.name);
  Motion out;
  out.name = motion.name;
  out.source = motion.source;
  out.format = motion.format;
  out.skeleton = CanonicalSkeleton();
  out.frame_rate_hz = motion.frame_rate_hz;
  out.frame_count = motion.frame_count;
  out.positions = CanonicalPositions(motion.positions, *mapping);
  out.labels = motion.labels;
  return out;
}

}  // namespace mocapdb::engine
