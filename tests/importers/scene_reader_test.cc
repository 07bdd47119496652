// Tests of importers/assimp_reader.h and its use by ParseMotion (issue 19) on small scenes
// written here: a hand-written glTF of two bones whose sampled frames are checked against
// slerp computed by hand, several animations in one file, a bone without keys, a file without
// animation, an animation that drives no node, truncated files, and format detection.
#include <assimp/scene.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "importers/assimp_reader.h"
#include "importers/internal/scene_motion.h"
#include "importers/labels.h"
#include "importers/motion_files.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

using ::mocapdb::testing::IsOk;
using ::mocapdb::testing::StatusIs;
using json = nlohmann::json;

std::string Base64(const std::string& bytes) {
  static constexpr char kTable[] =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 2]);
    out += kTable[(v >> 18) & 63];
    out += kTable[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kTable[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kTable[v & 63] : '=';
  }
  return out;
}

// A glTF 2.0 document under construction: float accessors over one embedded buffer.
class GltfBuilder {
 public:
  // Adds an accessor of `values` (count = values.size() / width) and returns its index.
  int Accessor(const std::vector<float>& values, int width) {
    const size_t offset = buffer_.size();
    buffer_.append(reinterpret_cast<const char*>(values.data()), values.size() * sizeof(float));
    const int count = static_cast<int>(values.size()) / width;
    doc_["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", values.size() * sizeof(float)}});
    json accessor = {{"bufferView", doc_["bufferViews"].size() - 1},
                     {"componentType", 5126},
                     {"count", count},
                     {"type", width == 1   ? "SCALAR"
                              : width == 3 ? "VEC3"
                                           : "VEC4"}};
    if (width == 1) {
      accessor["min"] = {values.front()};
      accessor["max"] = {values.back()};
    }
    doc_["accessors"].push_back(accessor);
    return static_cast<int>(doc_["accessors"].size()) - 1;
  }
  json& doc() { return doc_; }
  // The document with its buffer embedded, or named `uri` (then written by the caller: Buffer()).
  std::string Text(const std::string& uri = "") {
    json doc = doc_;
    doc["buffers"] = json::array(
        {{{"byteLength", buffer_.size()},
          {"uri", uri.empty() ? "data:application/octet-stream;base64," + Base64(buffer_) : uri}}});
    return doc.dump();
  }
  const std::string& Buffer() const { return buffer_; }

 private:
  json doc_ = {{"asset", {{"version", "2.0"}}},
               {"scene", 0},
               {"scenes", json::array({{{"nodes", {0}}}})},
               {"nodes", json::array({{{"name", "root"}, {"children", {1}}},
                                      {{"name", "child"}, {"translation", {0, 1, 0}}}})},
               {"bufferViews", json::array()},
               {"accessors", json::array()}};
  std::string buffer_;
};

// Unit quaternion (x, y, z, w) of `degrees` about the unit axis (ax, ay, az).
std::vector<float> Quat(double degrees, double ax, double ay, double az) {
  const double half = degrees * M_PI / 360;
  return {static_cast<float>(ax * std::sin(half)), static_cast<float>(ay * std::sin(half)),
          static_cast<float>(az * std::sin(half)), static_cast<float>(std::cos(half))};
}

// Three keys at 0, 1 and 2 s on "root": rotations 0°, 90° about (0.6, 0, 0.8) and 200° about
// z; translations (0,0,0), (1,0,0), (1,2,0) m; scales 1, 2, 2. "child" has no keys here.
void AddTurn(GltfBuilder* b) {
  const int times = b->Accessor({0, 1, 2}, 1);
  std::vector<float> rotations;
  for (const auto& q : {Quat(0, 0, 0, 1), Quat(90, 0.6, 0, 0.8), Quat(200, 0, 0, 1)}) {
    rotations.insert(rotations.end(), q.begin(), q.end());
  }
  const int rot = b->Accessor(rotations, 4);
  const int pos = b->Accessor({0, 0, 0, 1, 0, 0, 1, 2, 0}, 3);
  const int scale = b->Accessor({1, 1, 1, 2, 2, 2, 2, 2, 2}, 3);
  json animation = {{"name", "Turn"}, {"channels", json::array()}, {"samplers", json::array()}};
  int s = 0;
  for (const auto& [output, path] : std::vector<std::pair<int, std::string>>{
           {rot, "rotation"}, {pos, "translation"}, {scale, "scale"}}) {
    animation["samplers"].push_back(
        {{"input", times}, {"output", output}, {"interpolation", "LINEAR"}});
    animation["channels"].push_back({{"sampler", s++}, {"target", {{"node", 0}, {"path", path}}}});
  }
  b->doc()["animations"].push_back(animation);
}

// Two keys on "child" only: a rotation of 90° about x at 0 and 1 s.
void AddWave(GltfBuilder* b) {
  const int times = b->Accessor({0, 1}, 1);
  std::vector<float> rotations = Quat(90, 1, 0, 0);
  const std::vector<float> second = Quat(90, 1, 0, 0);
  rotations.insert(rotations.end(), second.begin(), second.end());
  const int rot = b->Accessor(rotations, 4);
  b->doc()["animations"].push_back(
      {{"name", "Wave"},
       {"samplers",
        json::array({{{"input", times}, {"output", rot}, {"interpolation", "LINEAR"}}})},
       {"channels",
        json::array({{{"sampler", 0}, {"target", {{"node", 1}, {"path", "rotation"}}}}})}});
}

struct Quaternion {
  double w, x, y, z;
};

// Slerp computed by hand: sin((1-t)θ)/sin θ a + sin(tθ)/sin θ b, the shorter way round.
Quaternion HandSlerp(const std::vector<float>& a, const std::vector<float>& b_in, double t) {
  std::vector<double> b(b_in.begin(), b_in.end());
  double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3];
  if (dot < 0) {
    for (double& v : b) v = -v;
    dot = -dot;
  }
  const double theta = std::acos(std::min(1.0, dot));
  const double wa = std::sin((1 - t) * theta) / std::sin(theta);
  const double wb = std::sin(t * theta) / std::sin(theta);
  return {wa * a[3] + wb * b[3], wa * a[0] + wb * b[0], wa * a[1] + wb * b[1],
          wa * a[2] + wb * b[2]};
}

// q (0, v) q* for a unit quaternion.
std::array<double, 3> Rotate(const Quaternion& q, const std::array<double, 3>& v) {
  const double tx = 2 * (q.y * v[2] - q.z * v[1]);
  const double ty = 2 * (q.z * v[0] - q.x * v[2]);
  const double tz = 2 * (q.x * v[1] - q.y * v[0]);
  return {v[0] + q.w * tx + (q.y * tz - q.z * ty), v[1] + q.w * ty + (q.z * tx - q.x * tz),
          v[2] + q.w * tz + (q.x * ty - q.y * tx)};
}

TEST(SceneReaderTest, HandWrittenGltfSamplesSlerpBetweenKeys) {
  GltfBuilder b;
  AddTurn(&b);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Motion> motions, ParseScene(b.Text(), "two_bones.gltf"));
  ASSERT_EQ(motions.size(), 1u);
  const Motion& m = motions[0];
  EXPECT_EQ(m.name, "two_bones");
  EXPECT_EQ(m.format, "gltf");
  EXPECT_EQ(m.frame_rate_hz, 30);  // glTF stores no rate
  EXPECT_EQ(m.frame_count, 61);    // 0 to 2 s at 30 Hz
  ASSERT_EQ(m.joint_count(), 2);
  EXPECT_EQ(m.skeleton.joints[0].name, "root");
  EXPECT_EQ(m.skeleton.joints[1].name, "child");
  EXPECT_EQ(m.skeleton.joints[1].parent, 0);
  EXPECT_TRUE(m.skeleton.joints[1].end_site);      // undriven leaf
  EXPECT_EQ(m.skeleton.joints[1].offset[1], 100);  // 1 m rest offset, in centimetres
  const std::vector<std::vector<float>> keys = {Quat(0, 0, 0, 1), Quat(90, 0.6, 0, 0.8),
                                                Quat(200, 0, 0, 1)};
  // Frames between keys, and on them: (frame, key before, fraction, root translation m, scale).
  struct Expect {
    int frame;
    int key;
    double t;
    std::array<double, 3> root;
    double scale;
  };
  for (const Expect& e :
       {Expect{0, 0, 0.0, {0, 0, 0}, 1}, Expect{10, 0, 1.0 / 3, {1.0 / 3, 0, 0}, 4.0 / 3},
        Expect{15, 0, 0.5, {0.5, 0, 0}, 1.5}, Expect{30, 1, 0.0, {1, 0, 0}, 2},
        Expect{41, 1, 11.0 / 30, {1, 22.0 / 30, 0}, 2},
        Expect{52, 1, 22.0 / 30, {1, 44.0 / 30, 0}, 2}}) {
    const Quaternion q = HandSlerp(keys[e.key], keys[e.key + 1], e.t);
    const std::array<double, 3> arm = Rotate(q, {0, e.scale, 0});  // child's rest offset, scaled
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(m.positions(e.frame, a), 100 * e.root[a], 1e-4) << "frame " << e.frame;
      EXPECT_NEAR(m.positions(e.frame, 3 + a), 100 * (e.root[a] + arm[a]), 1e-3)
          << "frame " << e.frame << " axis " << a;
    }
  }
  // Past the last key the last value holds: frame 60 is the key at 2 s.
  const std::array<double, 3> last = Rotate(HandSlerp(keys[1], keys[2], 1), {0, 2, 0});
  EXPECT_NEAR(m.positions(60, 3), 100 * (1 + last[0]), 1e-3);
  EXPECT_NEAR(m.positions(60, 4), 100 * (2 + last[1]), 1e-3);
}

TEST(SceneReaderTest, FpsOptionResamples) {
  GltfBuilder b;
  AddTurn(&b);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Motion> motions,
                               ParseScene(b.Text(), "two_bones.gltf", {.frame_rate_hz = 10}));
  EXPECT_EQ(motions[0].frame_rate_hz, 10);
  EXPECT_EQ(motions[0].frame_count, 21);
  EXPECT_NEAR(motions[0].positions(5, 0), 50, 1e-4);  // 0.5 s: root at x = 0.5 m
}

TEST(SceneReaderTest, SeveralAnimationsAreSeveralMotionsAndABoneWithoutKeysHoldsItsRest) {
  GltfBuilder b;
  AddTurn(&b);
  AddWave(&b);
  const std::string text = b.Text();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Motion> motions, ParseScene(text, "two_bones.gltf"));
  ASSERT_EQ(motions.size(), 2u);
  EXPECT_EQ(motions[0].name, "two_bones#Turn");
  EXPECT_EQ(motions[1].name, "two_bones#Wave");
  // Both motions share the file's skeleton; in Wave the root has no keys: it holds its rest
  // (the origin), and the child turns 90° about x: (0, 1, 0) m -> (0, 0, 1) m.
  ASSERT_EQ(motions[1].joint_count(), 2);
  EXPECT_EQ(motions[1].frame_count, 31);
  EXPECT_FALSE(motions[1].skeleton.joints[1].end_site);  // driven in one animation
  for (int f : {0, 15, 30}) {
    EXPECT_NEAR(motions[1].positions(f, 0), 0, 1e-6);
    EXPECT_NEAR(motions[1].positions(f, 3 + 1), 100, 1e-4);  // the child's own turn moves
    EXPECT_NEAR(motions[1].positions(f, 3 + 2), 0, 1e-4);    // only its children, of which
  }                                                          // it has none

  // ParseMotion (in the child process) wants one of them named.
  EXPECT_THAT(ParseMotion(text, "two_bones.gltf").status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "two_bones.gltf: holds 2 animations (Turn, Wave); choose one with "
                       "--animation NAME"));
  ParseOptions options;
  options.animation = "Wave";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion wave, ParseMotion(text, "two_bones.gltf", options));
  EXPECT_EQ(wave.name, "two_bones#Wave");
  EXPECT_EQ(wave.frame_count, 31);
  options.animation = "0";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion turn, ParseMotion(text, "two_bones.gltf", options));
  EXPECT_EQ(turn.name, "two_bones#Turn");
  options.animation = "Jump";
  EXPECT_THAT(ParseMotion(text, "two_bones.gltf", options).status(),
              StatusIs(StatusCode::kNotFound,
                       "two_bones.gltf: no animation 'Jump' (the file holds Turn, Wave)"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::vector<Motion> all, ParseMotions(text, "two_bones.gltf"));
  EXPECT_EQ(all.size(), 2u);
}

// Mixamo's names survive the import ("mixamorig:Hips", which the canonical "mixamo" table maps),
// and its "Character@Animation" file names give labels with a pattern.
TEST(SceneReaderTest, MixamoNamesAndFileNames) {
  GltfBuilder b;
  b.doc()["nodes"][0]["name"] = "mixamorig:Hips";
  b.doc()["nodes"][1]["name"] = "mixamorig:Spine";
  AddTurn(&b);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseMotion(b.Text(), "clips/Y Bot@Walking.gltf"));
  EXPECT_EQ(m.name, "Y Bot@Walking");
  EXPECT_EQ(m.skeleton.joints[0].name, "mixamorig:Hips");
  EXPECT_EQ(m.skeleton.joints[1].name, "mixamorig:Spine");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Labels labels, LabelsFromPattern("{character}@{content}", m.name));
  EXPECT_EQ(labels["character"], "Y Bot");
  EXPECT_EQ(labels["content"], "Walking");
}

// A .gltf's .bin is read from beside it, unless external files are refused (server uploads).
TEST(SceneReaderTest, GltfBuffersBesideTheFileAndTheUploadRule) {
  GltfBuilder b;
  AddTurn(&b);
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("mocapdb_gltf_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "two_bones.bin", std::ios::binary) << b.Buffer();
  const std::string text = b.Text("two_bones.bin");
  const std::string path = (dir / "two_bones.gltf").string();
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseMotion(text, path));
  EXPECT_EQ(m.frame_count, 61);
  ParseOptions upload;
  upload.scene_external_files = false;
  EXPECT_THAT(ParseMotion(text, path, upload).status(),
              StatusIs(StatusCode::kInvalidArgument, path + ": assimp: "));
  std::filesystem::remove_all(dir);
}

TEST(SceneReaderTest, NoAnimationIsAClearError) {
  GltfBuilder b;
  EXPECT_THAT(ParseMotion(b.Text(), "static.gltf").status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "static.gltf: no animation (a mesh-only or static scene): nothing to "
                       "import"));
}

TEST(SceneReaderTest, AnimationThatDrivesNoNodeIsAClearError) {
  aiScene scene;
  scene.mRootNode = new aiNode("Root");
  auto* channel = new aiNodeAnim();
  channel->mNodeName = aiString("Ghost");
  auto* animation = new aiAnimation();
  animation->mName = aiString("Take 001");
  animation->mNumChannels = 1;
  animation->mChannels = new aiNodeAnim* [1] { channel };
  scene.mNumAnimations = 1;
  scene.mAnimations = new aiAnimation* [1] { animation };
  EXPECT_THAT(internal::SceneToMotions(scene, "ghost.fbx", "fbx", {}).status(),
              StatusIs(StatusCode::kInvalidArgument,
                       "ghost.fbx: animation 'Take 001' drives no node of the scene (channels "
                       "name Ghost)"));
}

TEST(SceneReaderTest, TruncatedAndMalformedFilesFailNamingTheFile) {
  GltfBuilder b;
  AddTurn(&b);
  const std::string text = b.Text();
  const std::string cut = text.substr(0, text.size() / 2);
  EXPECT_EQ(DetectFormat(cut, "cut.gltf"), MotionFormat::kGltf);
  EXPECT_THAT(ParseMotion(cut, "cut.gltf").status(),
              StatusIs(StatusCode::kInvalidArgument, "cut.gltf: assimp: "));
  const std::string fbx = std::string("Kaydara FBX Binary  \0\x1a\x00", 23) + "\xe8\x1c";
  EXPECT_THAT(ParseMotion(fbx, "cut.fbx").status(),
              StatusIs(StatusCode::kInvalidArgument, "cut.fbx: assimp: "));
  EXPECT_THAT(ParseMotion("<?xml version=\"1.0\"?><COLLADA><libr", "cut.dae").status(),
              StatusIs(StatusCode::kInvalidArgument, "cut.dae: assimp: "));
}

TEST(SceneReaderTest, FormatsAreToldFromTheContent) {
  EXPECT_EQ(DetectFormat(std::string("Kaydara FBX Binary  \0", 21), "x.dat"), MotionFormat::kFbx);
  EXPECT_EQ(DetectFormat("; FBX 7.5.0 project file\n", "x.dat"), MotionFormat::kFbx);
  EXPECT_EQ(DetectFormat(std::string("glTF\x02\0\0\0", 8), "x.dat"), MotionFormat::kGltf);
  EXPECT_EQ(DetectFormat("{\"asset\": {\"version\": \"2.0\"}}", "x.dat"), MotionFormat::kGltf);
  EXPECT_EQ(DetectFormat("<?xml version=\"1.0\"?>\n<COLLADA version=\"1.4.1\">", "x.dat"),
            MotionFormat::kCollada);
  // A label sidecar is JSON but not glTF; extensions are the fallback.
  EXPECT_EQ(DetectFormat("{\"content\": 3}", "x.dat"), MotionFormat::kUnknown);
  EXPECT_EQ(DetectFormat("", "x.FBX"), MotionFormat::kFbx);
  EXPECT_EQ(DetectFormat("", "x.glb"), MotionFormat::kGltf);
  EXPECT_EQ(DetectFormat("", "x.dae"), MotionFormat::kCollada);
  EXPECT_EQ(MotionFormatName(MotionFormat::kCollada), "collada");
}

}  // namespace
}  // namespace mocapdb
