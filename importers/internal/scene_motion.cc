// From an assimp scene to motions: see scene_motion.h and ParseScene's contract in
// assimp_reader.h. aiMatrix4x4 is row-major for column vectors (translation in a4, b4, c4), so a
// node's world transform is parent_world * local.
#include "importers/internal/scene_motion.h"

#include <assimp/scene.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <set>
#include <string>
#include <unordered_map>

namespace mocapdb::internal {
namespace {

// World transforms are chained in double precision (assimp's keys and nodes are float), so that
// the chain adds no rounding of its own to the file's.
using Transform = aiMatrix4x4t<double>;

// The bound on position values per animation: 2^28 floats (1 GB), so that a file claiming a
// duration of years fails as a value instead of exhausting memory.
constexpr int64_t kMaxPositionValues = int64_t{1} << 28;
// How close to a whole frame a duration must be to count as one, in frames.
constexpr double kFrameSlack = 1e-3;
// Frames per second of formats that store no rate (glTF, Collada).
constexpr double kDefaultFrameRateHz = 30;
// glTF and Collada (as assimp gives it) are in metres; the archive's convention is centimetres.
constexpr double kCentimetresPerMetre = 100;

// A numeric scene metadata entry ("UnitScaleFactor", "UpAxis", ...), or `fallback`.
double MetaNumber(const aiScene& scene, std::string_view key, double fallback) {
  const aiMetadata* meta = scene.mMetaData;
  if (meta == nullptr) return fallback;
  for (unsigned i = 0; i < meta->mNumProperties; ++i) {
    if (std::string_view(meta->mKeys[i].C_Str()) != key) continue;
    const aiMetadataEntry& e = meta->mValues[i];
    if (e.mData == nullptr) return fallback;
    switch (e.mType) {
      case AI_INT32:
        return *static_cast<const int32_t*>(e.mData);
      case AI_UINT64:
        return static_cast<double>(*static_cast<const uint64_t*>(e.mData));
      case AI_FLOAT:
        return *static_cast<const float*>(e.mData);
      case AI_DOUBLE:
        return *static_cast<const double*>(e.mData);
      default:
        return fallback;
    }
  }
  return fallback;
}

// The transform from the file's frame to the archive's (centimetres, Y up, right-handed).
// FBX: UnitScaleFactor is centimetres per file unit; the file's coordinate axis maps to X, its
// up axis to Y and its front axis to Z, each with its sign (a left-handed result is mirrored in
// Z, the FBX SDK's own convention for a parity that does not fit).
aiMatrix4x4 ToArchive(const aiScene& scene, std::string_view format) {
  aiMatrix4x4 m;
  if (format != "fbx") {
    aiMatrix4x4::Scaling(aiVector3D(kCentimetresPerMetre), m);
    return m;
  }
  double unit = MetaNumber(scene, "UnitScaleFactor", 1);
  if (!std::isfinite(unit) || unit <= 0) unit = 1;
  const auto axis = [&](std::string_view key, int fallback) {
    const double v = MetaNumber(scene, key, fallback);
    return v >= 0 && v <= 2 ? static_cast<int>(v) : fallback;
  };
  const auto sign = [&](std::string_view key) {
    return MetaNumber(scene, key, 1) < 0 ? -1.0 : 1.0;
  };
  int coord = axis("CoordAxis", 0), up = axis("UpAxis", 1), front = axis("FrontAxis", 2);
  if (coord == up || up == front || coord == front) coord = 0, up = 1, front = 2;
  ai_real rows[3][3] = {};
  rows[0][coord] = static_cast<ai_real>(sign("CoordAxisSign") * unit);
  rows[1][up] = static_cast<ai_real>(sign("UpAxisSign") * unit);
  rows[2][front] = static_cast<ai_real>(sign("FrontAxisSign") * unit);
  m = aiMatrix4x4(rows[0][0], rows[0][1], rows[0][2], 0, rows[1][0], rows[1][1], rows[1][2], 0,
                  rows[2][0], rows[2][1], rows[2][2], 0, 0, 0, 0, 1);
  if (m.Determinant() < 0) {
    for (int c = 0; c < 3; ++c) m[2][c] = -m[2][c];
  }
  return m;
}

// The scene's nodes in pre-order, with parents and what each holds.
struct NodeTable {
  std::vector<const aiNode*> nodes;
  std::vector<int> parent;
  std::unordered_map<std::string, int> by_name;  // first node of each name
  std::vector<bool> holds_object;                // a mesh, camera or light

  void Add(const aiNode* node, int parent_index, const std::set<std::string>& objects) {
    const int index = static_cast<int>(nodes.size());
    nodes.push_back(node);
    parent.push_back(parent_index);
    by_name.emplace(node->mName.C_Str(), index);
    holds_object.push_back(node->mNumMeshes > 0 || objects.count(node->mName.C_Str()) > 0);
    for (unsigned c = 0; c < node->mNumChildren; ++c) {
      if (node->mChildren[c] != nullptr) Add(node->mChildren[c], index, objects);
    }
  }
  int Find(const aiString& name) const {
    const auto it = by_name.find(name.C_Str());
    return it == by_name.end() ? -1 : it->second;
  }
};

// True for an FBX Null model (assimp's node metadata "IsNull"): an object, not a bone.
bool IsFbxNull(const aiNode& node) {
  bool is_null = false;
  return node.mMetaData != nullptr && node.mMetaData->Get("IsNull", is_null) && is_null;
}

// Which nodes are joints (ParseScene's rule), as flags over the table. `moving`: driven by a
// channel whose keys are not all equal.
std::vector<bool> SelectJoints(const NodeTable& table, const std::vector<bool>& driven,
                               const std::vector<bool>& moving, const std::vector<bool>& bone) {
  const size_t n = table.nodes.size();
  std::vector<bool> joint(n, false);
  for (size_t i = 0; i < n; ++i) {
    if (!driven[i] && !bone[i]) continue;
    for (int a = static_cast<int>(i); a >= 0 && !joint[a]; a = table.parent[a]) joint[a] = true;
  }
  // Still single-child wrappers on top are not joints: the scene root, and an armature object
  // (an FBX Null, which Blender keys with constant values). A still bone stays (Bandai's
  // joint_Root).
  for (int top = 0; top >= 0 && joint[top] && !moving[top] && !bone[top] &&
                    (!driven[top] || IsFbxNull(*table.nodes[top]));) {
    int only_child = -1, children = 0;
    for (size_t c = top + 1; c < n; ++c) {
      if (table.parent[c] == top && joint[c]) only_child = static_cast<int>(c), ++children;
    }
    if (children != 1) break;
    joint[top] = false;
    top = only_child;
  }
  // The scene root is a joint only when driven or a bone, whatever it holds (assimp makes one
  // above a marker set's many roots).
  if (n > 0 && !driven[0] && !bone[0]) joint[0] = false;
  // Undriven subtrees below joints that hold no object: end sites and helper bones.
  std::vector<bool> object_below(n, false);
  for (size_t i = n; i-- > 0;) {
    if (table.holds_object[i]) object_below[i] = true;
    if (object_below[i] && table.parent[i] >= 0) object_below[table.parent[i]] = true;
  }
  for (size_t i = 1; i < n; ++i) {
    const int p = table.parent[i];
    if (!joint[i] && p >= 0 && joint[p] && !object_below[i]) joint[i] = true;
  }
  return joint;
}

aiVector3D SampleVector(const aiVectorKey* keys, unsigned n, double t, const aiVector3D& rest) {
  if (n == 0 || keys == nullptr) return rest;
  if (t <= keys[0].mTime) return keys[0].mValue;
  if (t >= keys[n - 1].mTime) return keys[n - 1].mValue;
  const aiVectorKey* b = std::upper_bound(
      keys, keys + n, t, [](double time, const aiVectorKey& k) { return time < k.mTime; });
  const aiVectorKey* a = b - 1;
  const double span = b->mTime - a->mTime;
  const auto f = static_cast<ai_real>(span > 0 ? (t - a->mTime) / span : 0);
  return a->mValue + (b->mValue - a->mValue) * f;
}

aiQuaternion SampleRotation(const aiQuatKey* keys, unsigned n, double t, const aiQuaternion& rest) {
  if (n == 0 || keys == nullptr) return rest;
  if (t <= keys[0].mTime) return keys[0].mValue;
  if (t >= keys[n - 1].mTime) return keys[n - 1].mValue;
  const aiQuatKey* b = std::upper_bound(
      keys, keys + n, t, [](double time, const aiQuatKey& k) { return time < k.mTime; });
  const aiQuatKey* a = b - 1;
  const double span = b->mTime - a->mTime;
  const auto f = static_cast<ai_real>(span > 0 ? (t - a->mTime) / span : 0);
  aiQuaternion out;
  aiQuaternion::Interpolate(out, a->mValue, b->mValue, f);  // slerp, the shorter way round
  return out.Normalize();
}

aiMatrix4x4 SampleLocal(const aiNodeAnim& channel, double t, const aiMatrix4x4& rest) {
  aiVector3D rest_scale, rest_position;
  aiQuaternion rest_rotation;
  rest.Decompose(rest_scale, rest_rotation, rest_position);
  return aiMatrix4x4(
      SampleVector(channel.mScalingKeys, channel.mNumScalingKeys, t, rest_scale),
      SampleRotation(channel.mRotationKeys, channel.mNumRotationKeys, t, rest_rotation),
      SampleVector(channel.mPositionKeys, channel.mNumPositionKeys, t, rest_position));
}

template <typename Key>
bool AllEqual(const Key* keys, unsigned n) {
  for (unsigned i = 1; i < n; ++i) {
    if (!(keys[i].mValue == keys[0].mValue)) return false;
  }
  return true;
}

bool IsConstant(const aiNodeAnim& c) {
  return AllEqual(c.mPositionKeys, c.mNumPositionKeys) &&
         AllEqual(c.mRotationKeys, c.mNumRotationKeys) &&
         AllEqual(c.mScalingKeys, c.mNumScalingKeys);
}

// The first and last key time of the channels that drive joints, in ticks.
bool KeyRange(const std::vector<const aiNodeAnim*>& channels, double* first, double* last) {
  bool any = false;
  const auto see = [&](double t) {
    if (!std::isfinite(t)) return;
    *first = any ? std::min(*first, t) : t;
    *last = any ? std::max(*last, t) : t;
    any = true;
  };
  for (const aiNodeAnim* c : channels) {
    if (c == nullptr) continue;
    if (c->mNumPositionKeys > 0)
      see(c->mPositionKeys[0].mTime), see(c->mPositionKeys[c->mNumPositionKeys - 1].mTime);
    if (c->mNumRotationKeys > 0)
      see(c->mRotationKeys[0].mTime), see(c->mRotationKeys[c->mNumRotationKeys - 1].mTime);
    if (c->mNumScalingKeys > 0)
      see(c->mScalingKeys[0].mTime), see(c->mScalingKeys[c->mNumScalingKeys - 1].mTime);
  }
  return any;
}

// The rate of the most frequent interval between keys, per second (a clip baked per frame has
// nearly all its keys one frame apart; assimp adds a few where the x, y and z curves' times
// differ), or 0 without intervals. Intervals are counted to the microsecond.
double BakedKeyRate(const std::vector<const aiNodeAnim*>& channels, double ticks_per_s) {
  std::map<int64_t, int64_t> count_by_us;
  const auto add = [&](const auto* keys, unsigned n) {
    for (unsigned i = 1; i < n; ++i) {
      const double us = (keys[i].mTime - keys[i - 1].mTime) / ticks_per_s * 1e6;
      if (us >= 1 && us < 1e9) ++count_by_us[std::llround(us)];
    }
  };
  for (const aiNodeAnim* c : channels) {
    if (c == nullptr) continue;
    add(c->mPositionKeys, c->mNumPositionKeys);
    add(c->mRotationKeys, c->mNumRotationKeys);
    add(c->mScalingKeys, c->mNumScalingKeys);
  }
  int64_t best_us = 0, best_count = 0;
  for (const auto& [us, count] : count_by_us) {
    if (count > best_count) best_us = us, best_count = count;
  }
  if (best_us == 0) return 0;
  const double rate = 1e6 / static_cast<double>(best_us);
  // Snap to a whole rate: 1/30 s is 33,333 us.
  return std::abs(rate - std::round(rate)) < 1e-3 * rate ? std::round(rate) : rate;
}

std::string ChannelNames(const aiAnimation& animation) {
  std::string names;
  for (unsigned c = 0; c < animation.mNumChannels && c < 4; ++c) {
    names += (c == 0 ? "" : ", ") + std::string(animation.mChannels[c]->mNodeName.C_Str());
  }
  if (animation.mNumChannels > 4) names += ", ...";
  return names.empty() ? "no channels" : "channels name " + names;
}

}  // namespace

Result<std::vector<Motion>> SceneToMotions(const aiScene& scene, std::string_view source_name,
                                           std::string_view format,
                                           const SceneParseOptions& options) {
  if (scene.mNumAnimations == 0 || scene.mRootNode == nullptr) {
    return Status::InvalidArgument(source_name,
                                   "no animation (a mesh-only or static scene): nothing to import");
  }
  std::set<std::string> objects;
  for (unsigned i = 0; i < scene.mNumCameras; ++i) objects.insert(scene.mCameras[i]->mName.C_Str());
  for (unsigned i = 0; i < scene.mNumLights; ++i) objects.insert(scene.mLights[i]->mName.C_Str());
  NodeTable table;
  table.Add(scene.mRootNode, -1, objects);
  const size_t n = table.nodes.size();

  // Per animation, the channel of each node (the first that names it).
  std::vector<bool> driven(n, false), moving(n, false), bone(n, false);
  std::vector<std::vector<const aiNodeAnim*>> tracks(scene.mNumAnimations,
                                                     std::vector<const aiNodeAnim*>(n, nullptr));
  for (unsigned a = 0; a < scene.mNumAnimations; ++a) {
    const aiAnimation& animation = *scene.mAnimations[a];
    for (unsigned c = 0; c < animation.mNumChannels; ++c) {
      const int node = table.Find(animation.mChannels[c]->mNodeName);
      if (node < 0 || tracks[a][node] != nullptr) continue;
      tracks[a][node] = animation.mChannels[c];
      driven[node] = true;
      if (!IsConstant(*animation.mChannels[c])) moving[node] = true;
    }
  }
  if (std::find(driven.begin(), driven.end(), true) == driven.end()) {
    const aiAnimation& first = *scene.mAnimations[0];
    return Status::InvalidArgument(source_name, "animation '" + std::string(first.mName.C_Str()) +
                                                    "' drives no node of the scene (" +
                                                    ChannelNames(first) + ")");
  }
  for (unsigned m = 0; m < scene.mNumMeshes; ++m) {
    for (unsigned b = 0; b < scene.mMeshes[m]->mNumBones; ++b) {
      const int node = table.Find(scene.mMeshes[m]->mBones[b]->mName);
      if (node >= 0) bone[node] = true;
    }
  }
  const std::vector<bool> is_joint = SelectJoints(table, driven, moving, bone);

  // The skeleton: joints in pre-order, parents the nearest joint above, names unique.
  Skeleton skeleton;
  std::vector<int> node_of;          // joint -> node
  std::vector<int> joint_of(n, -1);  // node -> joint
  std::vector<Transform> above(n);   // node -> world transform of its parent's frame
  const Transform to_archive(ToArchive(scene, format));
  std::set<std::string> names;
  for (size_t i = 0; i < n; ++i) {
    const int p = table.parent[i];
    above[i] = p < 0 ? to_archive : above[p] * Transform(table.nodes[p]->mTransformation);
    if (!is_joint[i]) continue;
    std::string name = table.nodes[i]->mName.C_Str();
    if (name.empty()) name = "node" + std::to_string(i);
    for (int k = 2; names.count(name) > 0; ++k) {
      name = std::string(table.nodes[i]->mName.C_Str()) + "_" + std::to_string(k);
    }
    names.insert(name);
    Joint joint;
    joint.name = name;
    joint.parent = p >= 0 ? joint_of[p] : -1;
    joint.end_site = table.nodes[i]->mNumChildren == 0 && !driven[i] && !bone[i];
    joint_of[i] = skeleton.joint_count();
    node_of.push_back(static_cast<int>(i));
    skeleton.joints.push_back(joint);
  }
  const int joints = skeleton.joint_count();
  // Rest-pose offsets in archive units.
  std::vector<aiVector3t<double>> rest(joints);
  for (int j = 0; j < joints; ++j) {
    const Transform world = above[node_of[j]] * Transform(table.nodes[node_of[j]]->mTransformation);
    rest[j] = aiVector3t<double>(world.a4, world.b4, world.c4);
    const aiVector3t<double> offset =
        skeleton.joints[j].parent >= 0 ? rest[j] - rest[skeleton.joints[j].parent] : rest[j];
    skeleton.joints[j].offset = {offset.x, offset.y, offset.z};
  }

  std::vector<Motion> motions;
  std::vector<std::string> labels;  // the animation name of each motion, for "<stem>#<name>"
  const std::string stem = std::filesystem::path(source_name).stem().string();
  for (unsigned a = 0; a < scene.mNumAnimations; ++a) {
    const aiAnimation& animation = *scene.mAnimations[a];
    std::vector<const aiNodeAnim*> channels(joints, nullptr);
    for (int j = 0; j < joints; ++j) channels[j] = tracks[a][node_of[j]];
    double first = 0, last = 0;
    if (!KeyRange(channels, &first, &last)) continue;  // drives no joint: not a motion
    const double ticks_per_s = animation.mTicksPerSecond > 0 ? animation.mTicksPerSecond : 1;
    double rate = options.frame_rate_hz;
    if (!(rate > 0)) {
      rate = format == "fbx" && animation.mTicksPerSecond > 0 ? animation.mTicksPerSecond
                                                              : kDefaultFrameRateHz;
      // Keys baked at a finer even rate than the time mode say so: assimp's FBX writer always
      // writes time mode 24 Hz, whatever the clip's rate.
      const double keyed = BakedKeyRate(channels, ticks_per_s);
      if (format == "fbx" && keyed > rate * (1 + kFrameSlack)) rate = keyed;
      // FBX stores rates as doubles that miss whole numbers (30.000000001): snap within 1e-4
      // relative, as the BVH reader does.
      if (std::abs(rate - std::round(rate)) < 1e-4 * rate) rate = std::round(rate);
    }
    const double seconds = (last - first) / ticks_per_s;
    // Key times are often floats (glTF): 4.8333287 s at 30 Hz is frame 145.
    const double frames_real = std::floor(seconds * rate + kFrameSlack) + 1;
    const std::string label =
        animation.mName.length > 0 ? animation.mName.C_Str() : std::to_string(a);
    if (!(frames_real * 3 * joints <= static_cast<double>(kMaxPositionValues))) {
      return Status::InvalidArgument(
          source_name, "animation '" + label + "' lasts " + std::to_string(seconds) +
                           " s: " + std::to_string(frames_real) + " frames of " +
                           std::to_string(joints) + " joints exceed 2^28 position values");
    }
    Motion motion;
    motion.name = stem;
    motion.source = std::string(source_name);
    motion.format = std::string(format);
    motion.skeleton = skeleton;
    motion.frame_rate_hz = rate;
    motion.frame_count = static_cast<int>(frames_real);
    motion.positions.resize(motion.frame_count, 3 * joints);
    std::vector<Transform> world(joints);
    for (int f = 0; f < motion.frame_count; ++f) {
      const double t = first + f * ticks_per_s / rate;
      for (int j = 0; j < joints; ++j) {
        const aiNode& node = *table.nodes[node_of[j]];
        const aiMatrix4x4 local = channels[j] != nullptr
                                      ? SampleLocal(*channels[j], t, node.mTransformation)
                                      : node.mTransformation;
        const int p = skeleton.joints[j].parent;
        world[j] = (p >= 0 ? world[p] : above[node_of[j]]) * Transform(local);
        motion.positions(f, 3 * j) = static_cast<float>(world[j].a4);
        motion.positions(f, 3 * j + 1) = static_cast<float>(world[j].b4);
        motion.positions(f, 3 * j + 2) = static_cast<float>(world[j].c4);
      }
    }
    motions.push_back(std::move(motion));
    labels.push_back(label);
  }
  if (motions.size() > 1) {
    for (size_t k = 0; k < motions.size(); ++k) motions[k].name = stem + "#" + labels[k];
  }
  return motions;
}

}  // namespace mocapdb::internal
