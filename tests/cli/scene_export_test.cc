// `mocapdb export --format glb|gltf|fbx|fbx-ascii` and `import` of scene files end to end
// (issue 19): the glb and the binary FBX exports opened by a real client, Debian's blender 3.4
// headless (tests/cli/blender/bone_positions.py): one armature, one action, and the bone
// positions Blender computes at several frames equal mocapdb's within 1e-3 of the body height;
// the binary FBX export (importers/fbx_binary.h) and the ASCII one imported again give the same
// joint positions, and Blender refuses the ASCII one, the documented limit; a marker capture
// exports as animated nodes; a batch where the parsing child of one file crashes (the test hook of
// importers/isolated_parse.h) fails that file alone; a file of two animations imports as two
// motions.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "importers/motion_files.h"
#include "tests/testing/blender.h"
#include "tests/testing/multi_animation.h"
#include "tests/testing/run_command.h"
#include "tests/testing/shared_data.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using mocapdb::testing::kBandai;
using mocapdb::testing::kMocapdb;
using mocapdb::testing::RunCommand;

std::string Q(const std::string& s) { return mocapdb::testing::ShellQuote(s); }

class SceneExportTest : public ::testing::Test {
 protected:
  void SetUp() override {
    MOCAPDB_REQUIRE_SHARED_DATA(kBandai);
    dir_ = fs::temp_directory_path() / ("mocapdb_scene_cli_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    db_ = (dir_ / "a.db").string();
    clip_ = kBandai + "/dataset-1_walk_active_001.bvh";
    const auto r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(clip_) + " --no-sidecar");
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  void TearDown() override { fs::remove_all(dir_); }

  // The stored positions of motion `id` (export --format json).
  json Positions(const std::string& id) {
    const auto r = RunCommand(kMocapdb + " export " + Q(db_) + " " + id + " --format json");
    EXPECT_EQ(r.exit_code, 0) << r.err;
    return json::parse(r.out);
  }

  static double BodyHeight(const json& motion) {
    double lo = 1e30, hi = -1e30;
    const json& row = motion["positions"][0];
    for (size_t j = 0; j + 2 < row.size(); j += 3) {
      lo = std::min(lo, row[j + 1].get<double>());
      hi = std::max(hi, row[j + 1].get<double>());
    }
    return hi - lo;
  }

  void ExpectBlenderSeesMocapdbsPositions(const std::string& format);
  double WorstAgainstFirst(const std::string& id);

  fs::path dir_;
  std::string db_, clip_;
};

// Exports motion 1 as `format` and opens it in Blender: one armature, one action, and at
// frames 0, 37, 90 and 145 every joint's bone where mocapdb has it, within 1e-3 of the body
// height (Blender is Z up in metres; the file's Y-up (x, y, z) is Blender's (x, -z, y)).
void SceneExportTest::ExpectBlenderSeesMocapdbsPositions(const std::string& format) {
  const std::string file =
      (dir_ / ("walk." + std::string(format == "glb" ? "glb" : "fbx"))).string();
  auto r = RunCommand(kMocapdb + " export " + Q(db_) + " 1 --format " + format + " -o " + Q(file));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string seen = (dir_ / "seen.json").string();
  r = mocapdb::testing::RunBlender("tests/cli/blender/bone_positions.py",
                                   Q(file) + " " + Q(seen) + " 30 0 37 90 145");
  ASSERT_EQ(r.exit_code, 0) << r.out << r.err;
  const json blender = json::parse(mocapdb::testing::ReadWholeFile(seen));
  EXPECT_EQ(blender["armatures"].size(), 1u) << blender["armatures"];
  EXPECT_EQ(blender["actions"].size(), 1u) << blender["actions"];
  const json ours = Positions("1");
  const double height = BodyHeight(ours);
  ASSERT_GT(height, 100);
  double worst = 0;
  int compared = 0;
  for (const int f : {0, 37, 90, 145}) {
    const json& bones = blender["frames"][std::to_string(f)];
    ASSERT_EQ(bones.size(), ours["joint_names"].size()) << "every joint is a bone";
    for (size_t j = 0; j < ours["joint_names"].size(); ++j) {
      const std::string name = ours["joint_names"][j];
      ASSERT_TRUE(bones.contains(name)) << name;
      const json& b = bones[name];
      const double x = 100 * b[0].get<double>(), y = 100 * b[2].get<double>(),
                   z = -100 * b[1].get<double>();
      const json& row = ours["positions"][f];
      worst = std::max({worst, std::abs(x - row[3 * j].get<double>()),
                        std::abs(y - row[3 * j + 1].get<double>()),
                        std::abs(z - row[3 * j + 2].get<double>())});
      ++compared;
    }
  }
  std::cout << "[ figures ] " << format << ": Blender vs mocapdb over " << compared
            << " bone positions: worst " << worst << " cm of " << height << "\n";
  EXPECT_LT(worst, 1e-3 * height);
}

TEST_F(SceneExportTest, GlbOpensInBlenderAsAnArmatureWithOneActionAtMocapdbsPositions) {
  MOCAPDB_REQUIRE_BLENDER();
  ExpectBlenderSeesMocapdbsPositions("glb");
}

TEST_F(SceneExportTest, BinaryFbxOpensInBlenderAsAnArmatureWithOneActionAtMocapdbsPositions) {
  MOCAPDB_REQUIRE_BLENDER();
  ExpectBlenderSeesMocapdbsPositions("fbx");
}

// The positions of motion `id` against motion 1's: the largest coordinate difference.
double SceneExportTest::WorstAgainstFirst(const std::string& id) {
  const json a = Positions("1"), b = Positions(id);
  EXPECT_EQ(b["frames"], a["frames"]);
  EXPECT_EQ(b["fps"], a["fps"]);
  EXPECT_EQ(b["joint_names"], a["joint_names"]);
  if (b["joint_names"] != a["joint_names"] || b["frames"] != a["frames"]) return 1e30;
  double worst = 0;
  for (size_t f = 0; f < a["positions"].size(); ++f) {
    for (size_t c = 0; c < a["positions"][f].size(); ++c) {
      worst = std::max(
          worst, std::abs(a["positions"][f][c].get<double>() - b["positions"][f][c].get<double>()));
    }
  }
  return worst;
}

TEST_F(SceneExportTest, FbxIsBinaryAndImportsBackToTheSamePositions) {
  const std::string fbx = (dir_ / "walk_out.fbx").string();
  auto r = RunCommand(kMocapdb + " export " + Q(db_) + " 1 --format fbx -o " + Q(fbx));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string bytes = mocapdb::testing::ReadWholeFile(fbx);
  EXPECT_EQ(bytes.substr(0, 23), std::string("Kaydara FBX Binary  \0\x1a\0", 23));
  EXPECT_EQ(bytes.substr(23, 4), std::string("\x4c\x1d\0\0", 4));  // version 7500
  r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(fbx) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(Positions("2")["format"], "fbx");
  const double worst = WorstAgainstFirst("2");
  EXPECT_LT(worst, 1e-4 * BodyHeight(Positions("1"))) << worst;
}

TEST_F(SceneExportTest, FbxAsciiImportsBackAndBlenderRefusesIt) {
  const std::string fbx = (dir_ / "walk_ascii.fbx").string();
  auto r = RunCommand(kMocapdb + " export " + Q(db_) + " 1 --format fbx-ascii -o " + Q(fbx));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_EQ(mocapdb::testing::ReadWholeFile(fbx).substr(0, 5), "; FBX");
  r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(fbx) + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const double worst = WorstAgainstFirst("2");
  EXPECT_LT(worst, 1e-4 * BodyHeight(Positions("1"))) << worst;
  if (!mocapdb::testing::BlenderPath().empty()) {
    r = mocapdb::testing::RunBlender("tests/cli/blender/bone_positions.py",
                                     Q(fbx) + " " + Q((dir_ / "x.json").string()) + " 30 0");
    EXPECT_NE(r.exit_code, 0);
    EXPECT_NE((r.out + r.err).find("ASCII FBX files are not supported"), std::string::npos);
  }
  r = RunCommand(kMocapdb + " export " + Q(db_) + " 1 --format glb");
  EXPECT_EQ(r.exit_code, 3);
  EXPECT_NE(r.err.find("--format glb: needs -o FILE"), std::string::npos) << r.err;
}

TEST_F(SceneExportTest, MarkerCaptureExportsAsAnimatedNodes) {
  const std::string trc = std::string(MOCAPDB_SHARED_DATA) + "/samples/c3d/TRCSamples/MOTEK/T.trc";
  MOCAPDB_REQUIRE_SHARED_DATA(trc);
  auto r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(trc));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const std::string glb = (dir_ / "markers.glb").string();
  r = RunCommand(kMocapdb + " export " + Q(db_) + " 2 --format glb -o " + Q(glb));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(glb));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json a = Positions("2"), b = Positions("3");
  ASSERT_EQ(b["joint_names"], a["joint_names"]);
  EXPECT_EQ(b["frames"], a["frames"]);
  double worst = 0;
  int gaps = 0;
  for (size_t f = 0; f < a["positions"].size(); ++f) {
    for (size_t c = 0; c < a["positions"][f].size(); ++c) {
      if (!a["positions"][f][c].is_number()) {  // a gap: interpolated in the export
        ++gaps;
        continue;
      }
      worst = std::max(
          worst, std::abs(a["positions"][f][c].get<double>() - b["positions"][f][c].get<double>()));
    }
  }
  EXPECT_LT(worst, 1e-3) << worst << " (" << gaps << " gap values)";
}

TEST_F(SceneExportTest, AChildCrashFailsItsFileAloneInABatch) {
  const std::string good = (dir_ / "good.glb").string(), hooked = (dir_ / "hooked.glb").string();
  ASSERT_EQ(RunCommand(kMocapdb + " export " + Q(db_) + " 1 --format glb -o " + Q(good)).exit_code,
            0);
  fs::copy_file(good, hooked);
  // The copy's content equals the original: make it differ so that it is not skipped.
  const std::string first = (dir_ / "first.glb").string();
  ASSERT_EQ(
      RunCommand(kMocapdb + " export " + Q(db_) + " 1 --frames 0:50 --format glb -o " + Q(first))
          .exit_code,
      0);
  const auto r = RunCommand("MOCAPDB_TEST_CHILD_FAULT=crash:hooked " + kMocapdb + " import " +
                            Q(db_) + " " + Q(first) + " " + Q(hooked) + " " + Q(good));
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_NE(r.err.find("hooked.glb: the parser crashed (signal 6, Aborted); nothing of the file "
                       "was imported"),
            std::string::npos)
      << r.err;
  const auto list = RunCommand(kMocapdb + " list " + Q(db_) + " --json");
  const json motions = json::parse(list.out);
  ASSERT_EQ(motions.size(), 3u) << list.out;  // the BVH, first and good
  EXPECT_EQ(motions[1]["name"], "first");
  EXPECT_EQ(motions[2]["name"], "good");
}

// A glTF of two animations of the clip (frames 0-69 and 70-145, written by assimp and merged:
// tests/testing/multi_animation.h) imports as two motions "<stem>#<animation>" with the labels of
// the file name, counted as motions in the summary, and again as two skips.
TEST_F(SceneExportTest, SeveralAnimationsOfOneFileImportAsSeveralMotions) {
  const mocapdb::Result<mocapdb::Motion> bvh = mocapdb::ReadMotionFile(clip_);
  ASSERT_TRUE(bvh.ok()) << bvh.status().message();
  const fs::path file = dir_ / "dataset-1_walk_active_001.gltf";
  const mocapdb::Status written =
      mocapdb::testing::WriteMultiAnimationGltf(*bvh, {{"Start", 0, 69}, {"End", 70, 145}}, file);
  ASSERT_TRUE(written.ok()) << written.message();
  auto r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(file.string()) +
                      " --labels '{dataset}_{content}_{style}_{take}' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const json summary = json::parse(r.out);
  EXPECT_EQ(summary["files"], 1);
  EXPECT_EQ(summary["inserted"], 2);
  EXPECT_EQ(summary["failed"], 0);
  EXPECT_EQ(summary["formats"], json({{"gltf", 1}}));
  ASSERT_EQ(summary["results"].size(), 2u) << r.out;
  EXPECT_EQ(summary["results"][0]["name"], "dataset-1_walk_active_001#Start");
  EXPECT_EQ(summary["results"][0]["frames"], 70);
  EXPECT_EQ(summary["results"][1]["name"], "dataset-1_walk_active_001#End");
  EXPECT_EQ(summary["results"][1]["frames"], 76);
  const json listed = json::parse(RunCommand(kMocapdb + " list " + Q(db_) + " --json").out);
  ASSERT_EQ(listed.size(), 3u);
  for (int k : {1, 2}) {
    EXPECT_EQ(listed[k]["labels"]["content"], "walk");
    EXPECT_EQ(listed[k]["labels"]["take"], "001");
  }
  // The positions are the clip's (the first one's frames 70-145 for "#End").
  const json whole = Positions("1"), end = Positions("dataset-1_walk_active_001#End");
  ASSERT_EQ(end["joint_names"], whole["joint_names"]);
  double worst = 0;
  for (size_t f = 0; f < end["positions"].size(); ++f) {
    for (size_t c = 0; c < end["positions"][f].size(); ++c) {
      worst = std::max(worst, std::abs(end["positions"][f][c].get<double>() -
                                       whole["positions"][f + 70][c].get<double>()));
    }
  }
  EXPECT_LT(worst, 1e-4 * BodyHeight(whole));
  r = RunCommand(kMocapdb + " import " + Q(db_) + " " + Q(file.string()));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("1 files (1 gltf): 0 inserted, 0 updated, 2 skipped, 0 failed"),
            std::string::npos)
      << r.out;
}

}  // namespace
