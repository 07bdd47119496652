// A motion as a glTF scene through assimp: see assimp_writer.h. The scene is built with new[]
// arrays because aiScene's destructor frees them that way.
#include "importers/assimp_writer.h"

#include <assimp/material.h>
#include <assimp/scene.h>

#include <assimp/Exporter.hpp>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include "importers/fbx_binary.h"

namespace mocapdb {
namespace {

// The file's units per archive centimetre: glTF is in metres; FBX (UnitScaleFactor 1, as
// assimp writes it) in centimetres.
constexpr double kGltfUnitsPerCm = 0.01;
constexpr double kFbxUnitsPerCm = 1;
// Half the size of the token triangle at each joint, centimetres.
constexpr double kTriangleHalfSizeCm = 1;

aiVector3D Scaled(double unit, double x, double y, double z) {
  return aiVector3D(static_cast<ai_real>(x * unit), static_cast<ai_real>(y * unit),
                    static_cast<ai_real>(z * unit));
}

bool HasBvhChannels(const Motion& motion) {
  return motion.format == "bvh" && motion.skeleton.channel_count() > 0 &&
         motion.channels.size() ==
             static_cast<size_t>(motion.frame_count) * motion.skeleton.channel_count();
}

// Local translation and rotation of joint j at frame f from BVH channels (forward_kinematics.h).
void BvhLocal(const Motion& motion, double unit, int j, int f, aiVector3D* t, aiQuaternion* r) {
  const Joint& joint = motion.skeleton.joints[j];
  double local[3] = {joint.offset[0], joint.offset[1], joint.offset[2]};
  const double* values = motion.channels.data() +
                         static_cast<size_t>(f) * motion.skeleton.channel_count() +
                         motion.skeleton.channel_offset(j);
  aiMatrix3x3 rotation;
  for (size_t c = 0; c < joint.channels.size(); ++c) {
    const ChannelType type = joint.channels[c];
    if (IsPosition(type)) {
      local[ChannelAxis(type)] = values[c];
      continue;
    }
    const aiVector3D axis(ChannelAxis(type) == 0, ChannelAxis(type) == 1, ChannelAxis(type) == 2);
    aiMatrix3x3 step;
    aiMatrix3x3::Rotation(static_cast<ai_real>(values[c] * M_PI / 180), axis, step);
    rotation = rotation * step;
  }
  *t = Scaled(unit, local[0], local[1], local[2]);
  *r = aiQuaternion(rotation);
}

// Joint j's position relative to its parent at frame f (world for a root), or false in a gap.
bool PositionLocal(const Motion& motion, double unit, int j, int f, aiVector3D* t) {
  const int p = motion.skeleton.joints[j].parent;
  double v[3];
  for (int a = 0; a < 3; ++a) {
    v[a] = motion.positions(f, 3 * j + a) - (p >= 0 ? motion.positions(f, 3 * p + a) : 0.0);
    if (!std::isfinite(v[a])) return false;
  }
  *t = Scaled(unit, v[0], v[1], v[2]);
  return true;
}

// Rest (first valid frame, or OFFSET for BVH) local translation of every joint, metres.
std::vector<aiVector3D> RestTranslations(const Motion& motion, double unit, bool bvh, int first,
                                         int last) {
  std::vector<aiVector3D> rest(motion.joint_count());
  for (int j = 0; j < motion.joint_count(); ++j) {
    const auto& o = motion.skeleton.joints[j].offset;
    rest[j] = Scaled(unit, o[0], o[1], o[2]);
    if (bvh) continue;
    for (int f = first; f <= last; ++f) {
      if (PositionLocal(motion, unit, j, f, &rest[j])) break;
    }
  }
  return rest;
}

aiNodeAnim* JointChannel(const Motion& motion, double unit, bool bvh, int j, int first, int last,
                         double tick) {
  auto* channel = new aiNodeAnim();
  channel->mNodeName = aiString(motion.skeleton.joints[j].name);
  std::vector<aiVectorKey> positions;
  std::vector<aiQuatKey> rotations;
  for (int f = first; f <= last; ++f) {
    const double time = (f - first) * tick;
    aiVector3D t;
    aiQuaternion r;
    if (bvh) {
      BvhLocal(motion, unit, j, f, &t, &r);
    } else if (!PositionLocal(motion, unit, j, f, &t)) {
      continue;
    }
    positions.emplace_back(time, t);
    rotations.emplace_back(time, r);
  }
  if (positions.empty()) {  // a joint with no valid frame: one rest key
    positions.emplace_back(0.0, aiVector3D());
    rotations.emplace_back(0.0, aiQuaternion());
  }
  channel->mNumPositionKeys = static_cast<unsigned>(positions.size());
  channel->mPositionKeys = new aiVectorKey[positions.size()];
  std::copy(positions.begin(), positions.end(), channel->mPositionKeys);
  channel->mNumRotationKeys = static_cast<unsigned>(rotations.size());
  channel->mRotationKeys = new aiQuatKey[rotations.size()];
  std::copy(rotations.begin(), rotations.end(), channel->mRotationKeys);
  channel->mNumScalingKeys = 1;
  channel->mScalingKeys = new aiVectorKey[1];
  channel->mScalingKeys[0] = aiVectorKey(0.0, aiVector3D(1, 1, 1));
  return channel;
}

// A mesh of one small triangle per joint, each vertex bound to its joint alone, so that readers
// see a skin and build an armature of all the joints.
aiMesh* TokenSkin(const Motion& motion, double unit, const std::vector<aiVector3D>& rest_world) {
  const unsigned joints = static_cast<unsigned>(motion.joint_count());
  auto* mesh = new aiMesh();
  mesh->mName = aiString("skeleton_skin");
  mesh->mPrimitiveTypes = aiPrimitiveType_TRIANGLE;
  mesh->mMaterialIndex = 0;
  mesh->mNumVertices = 3 * joints;
  mesh->mVertices = new aiVector3D[3 * joints];
  mesh->mNormals = new aiVector3D[3 * joints];
  mesh->mNumFaces = joints;
  mesh->mFaces = new aiFace[joints];
  mesh->mNumBones = joints;
  mesh->mBones = new aiBone*[joints];
  for (unsigned j = 0; j < joints; ++j) {
    const aiVector3D& p = rest_world[j];
    const auto h = static_cast<ai_real>(kTriangleHalfSizeCm * unit);
    mesh->mVertices[3 * j] = p + aiVector3D(-h, 0, 0);
    mesh->mVertices[3 * j + 1] = p + aiVector3D(h, 0, 0);
    mesh->mVertices[3 * j + 2] = p + aiVector3D(0, 2 * h, 0);
    for (unsigned v = 0; v < 3; ++v) mesh->mNormals[3 * j + v] = aiVector3D(0, 0, 1);
    aiFace& face = mesh->mFaces[j];
    face.mNumIndices = 3;
    face.mIndices = new unsigned[3]{3 * j, 3 * j + 1, 3 * j + 2};
    auto* bone = new aiBone();
    bone->mName = aiString(motion.skeleton.joints[j].name);
    aiMatrix4x4::Translation(-p, bone->mOffsetMatrix);  // the inverse of the rest pose
    bone->mNumWeights = 3;
    bone->mWeights = new aiVertexWeight[3];
    for (unsigned v = 0; v < 3; ++v) bone->mWeights[v] = aiVertexWeight(3 * j + v, 1.0f);
    mesh->mBones[j] = bone;
  }
  return mesh;
}

std::unique_ptr<aiScene> BuildScene(const Motion& motion, int first, int last, bool fbx) {
  const bool bvh = HasBvhChannels(motion);
  const int joints = motion.joint_count();
  const double unit = fbx ? kFbxUnitsPerCm : kGltfUnitsPerCm;
  const std::vector<aiVector3D> rest = RestTranslations(motion, unit, bvh, first, last);
  auto scene = std::make_unique<aiScene>();
  scene->mRootNode = new aiNode("Scene");
  std::vector<aiNode*> nodes(joints);
  std::vector<std::vector<aiNode*>> children(joints + 1);  // [joints] = the root's
  std::vector<aiVector3D> rest_world(joints);
  for (int j = 0; j < joints; ++j) {
    nodes[j] = new aiNode(motion.skeleton.joints[j].name);
    aiMatrix4x4::Translation(rest[j], nodes[j]->mTransformation);
    const int p = motion.skeleton.joints[j].parent;
    rest_world[j] = (p >= 0 ? rest_world[p] : aiVector3D()) + rest[j];
    children[p >= 0 ? p : joints].push_back(nodes[j]);
  }
  auto* mesh_node = new aiNode("skeleton_skin");
  mesh_node->mNumMeshes = 1;
  mesh_node->mMeshes = new unsigned[1]{0};
  children[joints].push_back(mesh_node);
  const auto attach = [&](aiNode* parent, const std::vector<aiNode*>& kids) {
    if (kids.empty()) return;
    parent->mNumChildren = static_cast<unsigned>(kids.size());
    parent->mChildren = new aiNode*[kids.size()];
    for (size_t k = 0; k < kids.size(); ++k) {
      parent->mChildren[k] = kids[k];
      kids[k]->mParent = parent;
    }
  };
  for (int j = 0; j < joints; ++j) attach(nodes[j], children[j]);
  attach(scene->mRootNode, children[joints]);

  scene->mNumMeshes = 1;
  scene->mMeshes = new aiMesh* [1] { TokenSkin(motion, unit, rest_world) };
  scene->mNumMaterials = 1;
  scene->mMaterials = new aiMaterial* [1] { new aiMaterial() };

  auto* animation = new aiAnimation();
  animation->mName = aiString(motion.name);
  const double rate = motion.frame_rate_hz > 0 ? motion.frame_rate_hz : 30;
  animation->mTicksPerSecond = fbx ? 1 : rate;
  animation->mDuration = fbx ? std::ceil((last - first) / rate) : last - first;
  animation->mNumChannels = static_cast<unsigned>(joints);
  animation->mChannels = new aiNodeAnim*[joints];
  for (int j = 0; j < joints; ++j)
    animation->mChannels[j] = JointChannel(motion, unit, bvh, j, first, last, fbx ? 1 / rate : 1);
  scene->mNumAnimations = 1;
  scene->mAnimations = new aiAnimation* [1] { animation };
  return scene;
}

}  // namespace

Status WriteScene(const Motion& motion, int first, int last, std::string_view format,
                  const std::filesystem::path& path) {
  if (format != "glb" && format != "gltf" && format != "fbx" && format != "fbx-ascii") {
    return Status::InvalidArgument("--format " + std::string(format),
                                   "expected fbx, fbx-ascii, gltf or glb");
  }
  if (motion.joint_count() == 0 || first < 0 || last < first || last >= motion.frame_count) {
    return Status::InvalidArgument(motion.name, "frames " + std::to_string(first) + ":" +
                                                    std::to_string(last) + " of " +
                                                    std::to_string(motion.frame_count));
  }
  const bool fbx = format == "fbx" || format == "fbx-ascii";
  const std::unique_ptr<aiScene> scene = BuildScene(motion, first, last, fbx);
  Assimp::Exporter exporter;
  if (format == "fbx") {
    // assimp's binary FBX lacks its nested-block sentinels: completed by fbx_binary.h.
    const aiExportDataBlob* blob = exporter.ExportToBlob(scene.get(), "fbx");
    if (blob == nullptr) {
      return Status::IOError(path.string(), "assimp: " + std::string(exporter.GetErrorString()));
    }
    MOCAPDB_ASSIGN_OR_RETURN(
        const std::string bytes,
        CompleteAssimpBinaryFbx(std::string_view(static_cast<const char*>(blob->data), blob->size),
                                motion.frame_rate_hz));
    std::ofstream out(path, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      return Status::IOError(path.string(),
                             "could not be written: " + std::string(std::strerror(errno)));
    }
    return Status::Ok();
  }
  const char* id = format == "glb" ? "glb2" : format == "gltf" ? "gltf2" : "fbxa";
  if (exporter.Export(scene.get(), id, path.string()) != aiReturn_SUCCESS) {
    return Status::IOError(path.string(), "assimp: " + std::string(exporter.GetErrorString()));
  }
  return Status::Ok();
}

}  // namespace mocapdb
