// FBX and glTF fixtures made here from a real Bandai Namco clip (issue 19), never stored in the
// repository: a binary FBX 7.4 and a Collada file written by Debian's blender 3.4 headless (its
// own BVH importer and exporters: tests/importers/blender/bvh_export.py), and a binary FBX 7.5
// (assimp's writer completed by importers/fbx_binary.h), an ASCII FBX, a glb and a gltf written by
// assimp (WriteScene). Each is imported and compared with the BVH import of the same clip: every
// joint of the file matches the BVH joint of its name within 1e-4 of the body height, the frame
// count and rate are equal.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <string>

#include "importers/assimp_writer.h"
#include "importers/motion_files.h"
#include "tests/testing/blender.h"
#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;
using ::mocapdb::testing::IsOk;

const fs::path kClip =
    fs::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data" / "dataset-1_walk_active_001.bvh";

// Highest minus lowest joint height in the first frame: the body height the tolerance scales.
double BodyHeight(const Motion& m) {
  double lo = 1e30, hi = -1e30;
  for (int j = 0; j < m.joint_count(); ++j) {
    lo = std::min<double>(lo, m.positions(0, 3 * j + 1));
    hi = std::max<double>(hi, m.positions(0, 3 * j + 1));
  }
  return hi - lo;
}

// The largest distance of any coordinate of `got`'s joints from the BVH joint of the same
// name, over all frames; `missing` counts joints of `got` the BVH lacks.
double WorstDifference(const Motion& got, const Motion& bvh, int* matched, int* missing) {
  double worst = 0;
  *matched = *missing = 0;
  for (int j = 0; j < got.joint_count(); ++j) {
    const int b = bvh.skeleton.FindJoint(got.skeleton.joints[j].name);
    if (b < 0) {
      ++*missing;
      continue;
    }
    ++*matched;
    for (int f = 0; f < std::min(got.frame_count, bvh.frame_count); ++f) {
      for (int a = 0; a < 3; ++a) {
        worst = std::max<double>(
            worst, std::abs(got.positions(f, 3 * j + a) - bvh.positions(f, 3 * b + a)));
      }
    }
  }
  return worst;
}

class SceneRealDataTest : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kClip);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(bvh_, ReadMotionFile(kClip));
    dir_ = fs::temp_directory_path() / ("mocapdb_scene_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  void ExpectSameAsBvh(const Motion& got, int expected_joints) {
    EXPECT_EQ(got.frame_count, bvh_.frame_count);
    EXPECT_EQ(got.frame_rate_hz, bvh_.frame_rate_hz);
    int matched = 0, missing = 0;
    const double worst = WorstDifference(got, bvh_, &matched, &missing);
    EXPECT_EQ(matched, expected_joints);
    EXPECT_EQ(missing, 0);
    const double height = BodyHeight(bvh_);
    EXPECT_GT(height, 100);  // centimetres: a person
    EXPECT_LT(worst, 1e-4 * height) << "worst " << worst << " cm of " << height;
    std::cout << "[ figures ] " << got.source << ": " << matched << " joints, worst " << worst
              << " cm (" << worst / height << " of the body height)\n";
  }

  Motion bvh_;
  fs::path dir_;
};

TEST_F(SceneRealDataTest, BlenderBinaryFbxMatchesTheBvh) {
  MOCAPDB_REQUIRE_BLENDER();
  const fs::path fbx = dir_ / "walk_blender.fbx";
  const testing::CommandResult r = testing::RunBlender(
      "tests/importers/blender/bvh_export.py",
      testing::ShellQuote(kClip.string()) + " " + testing::ShellQuote(fbx.string()) + " 0.01 Y");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::string bytes, ReadFileBytes(fbx));
  ASSERT_GT(bytes.size(), 27u);
  EXPECT_EQ(bytes.substr(0, 21), std::string("Kaydara FBX Binary  \0", 21));
  uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 23, 4);
  EXPECT_EQ(version, 7400u);  // binary FBX 7.4, as Blender, Maya and Unreal write it
  EXPECT_EQ(DetectFormat(bytes, "x.dat"), MotionFormat::kFbx);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion got, ParseMotion(bytes, fbx));
  EXPECT_EQ(got.format, "fbx");
  // Blender writes no End Sites (add_leaf_bones off): the 22 bones of the BVH.
  ExpectSameAsBvh(got, 22);
}

TEST_F(SceneRealDataTest, BlenderColladaMatchesTheBvh) {
  MOCAPDB_REQUIRE_BLENDER();
  const fs::path dae = dir_ / "walk_blender.dae";
  const testing::CommandResult r = testing::RunBlender(
      "tests/importers/blender/bvh_export.py",
      testing::ShellQuote(kClip.string()) + " " + testing::ShellQuote(dae.string()) + " 0.01 Y");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  MOCAPDB_ASSERT_OK_AND_ASSIGN(std::string bytes, ReadFileBytes(dae));
  EXPECT_EQ(DetectFormat(bytes, "x.dat"), MotionFormat::kCollada);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion got, ParseMotion(bytes, dae));
  EXPECT_EQ(got.format, "collada");
  // Blender's Collada has no channel for the still joint_Root, which then counts as a wrapper
  // above the skeleton: 21 of the 22 bones; its matrices are printed to 6 digits.
  ExpectSameAsBvh(got, 21);
}

TEST_F(SceneRealDataTest, WrittenFbxBinaryAndAsciiAndGlbMatchTheBvh) {
  for (const std::string format : {"fbx", "fbx-ascii", "glb", "gltf"}) {
    SCOPED_TRACE(format);
    const fs::path file = dir_ / ("walk." + std::string(format == "fbx-ascii" ? "a.fbx" : format));
    ASSERT_THAT(WriteScene(bvh_, 0, bvh_.frame_count - 1, format, file), IsOk());
    MOCAPDB_ASSERT_OK_AND_ASSIGN(std::string bytes, ReadFileBytes(file));
    if (format == "fbx") {  // binary FBX 7.5 (fbx_binary.h)
      EXPECT_EQ(bytes.substr(0, 27), std::string("Kaydara FBX Binary  \0\x1a\0\x4c\x1d\0\0", 27));
    }
    if (format == "fbx-ascii") {
      EXPECT_EQ(bytes.substr(0, 5), "; FBX");
    }
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion got, ParseMotion(bytes, file));
    EXPECT_EQ(got.format, format.substr(0, 3) == "fbx" ? "fbx" : "gltf");
    EXPECT_EQ(got.frame_rate_hz, bvh_.frame_rate_hz);
    ExpectSameAsBvh(got, bvh_.joint_count());  // End Sites included
  }
}

}  // namespace
}  // namespace mocapdb
