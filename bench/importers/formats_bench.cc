// Import throughput per format (issue 6): ParseMotion on sample files of every format, the bytes
// read into memory first so that only parsing (and forward kinematics) is timed. Named runs
// BM_Parse/<file>: the CMU BVH 131_01 (the baseline of the others' ratio, measured in the same
// run), the CMU AMC 02_01 with its ASF (forward kinematics included), the C3D sample01 capture
// in Intel integer (Eb015pi) and DEC float (Eb015vr) encodings, mocap36 (OptiTrack), and the
// TRC T.trc. Counters: bytes_per_second (MB/s of file) and frames_per_second; the README gives
// each format's MB/s as a ratio to the BVH run of the same invocation. Figures, never pass/fail.
// Issue 19, FBX, glTF and Collada through assimp: the shared data holds none, so the program
// first writes 131_01 (the BVH baseline's clip) as glb, gltf (+ .bin), binary FBX 7.5 and ASCII
// FBX with WriteScene (what `mocapdb export` writes: assimp's writers, the binary FBX completed
// by importers/fbx_binary.h) and, when Debian's blender is installed, as binary FBX 7.4 with
// Blender's exporter (tests/importers/blender/bvh_export.py), into a temporary folder. Runs
// BM_Parse/<n> (ParseMotion: the helper process, what `mocapdb import` does) for each, and
// BM_ParseScene/<n> (ParseScene in this process: assimp and the sampling alone), so that the
// cost of the isolation is their difference. The scene runs and a second BVH run are timed by the
// wall clock (the helper's CPU time is not this process's).
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "importers/assimp_reader.h"
#include "importers/assimp_writer.h"
#include "importers/motion_files.h"

namespace mocapdb {
namespace {

struct Sample {
  const char* label;
  const char* path;  // under MOCAPDB_SHARED_DATA/samples, or a file name under SceneFolder()
  bool scene = false;
};

constexpr Sample kSamples[] = {
    {"bvh", "bvh/131_01.bvh"},
    {"amc", "asf_amc/02_01.amc"},
    {"c3d_intel_int", "c3d/C3DSamples/c3d.org/sample01/Eb015pi.c3d"},
    {"c3d_dec_float", "c3d/C3DSamples/c3d.org/sample01/Eb015vr.c3d"},
    {"c3d_optitrack", "c3d/C3DSamples/others/mocap36.c3d"},
    {"trc", "c3d/TRCSamples/MOTEK/T.trc"},
    {"glb (assimp)", "131_01.glb", true},
    {"gltf + bin (assimp)", "131_01.gltf", true},
    {"fbx binary (mocapdb export)", "131_01.fbx", true},
    {"fbx ascii (assimp)", "131_01_ascii.fbx", true},
    {"fbx binary (blender)", "131_01_blender.fbx", true},
};

const std::filesystem::path kBvhClip =
    std::filesystem::path(MOCAPDB_SHARED_DATA) / "samples" / "bvh" / "131_01.bvh";

// The scene samples, written once per run (see the file comment).
const std::filesystem::path& SceneFolder() {
  static const std::filesystem::path folder = [] {
    const auto dir = std::filesystem::temp_directory_path() / "mocapdb_formats_bench";
    std::filesystem::create_directories(dir);
    Result<Motion> motion = ReadMotionFile(kBvhClip);
    if (!motion.ok()) return dir;
    for (const std::string format : {"glb", "gltf", "fbx", "fbx-ascii"}) {
      const std::string name = format == "fbx-ascii" ? "131_01_ascii.fbx" : "131_01." + format;
      const Status s = WriteScene(*motion, 0, motion->frame_count - 1, format, dir / name);
      if (!s.ok()) std::cerr << s.ToString() << "\n";
    }
    const std::string script =
        std::string(MOCAPDB_SOURCE_DIR) + "/tests/importers/blender/bvh_export.py";
    if (std::filesystem::exists("/usr/bin/blender")) {
      const std::string command = "/usr/bin/blender -b --factory-startup --python '" + script +
                                  "' -- '" + kBvhClip.string() + "' '" +
                                  (dir / "131_01_blender.fbx").string() +
                                  "' 0.01 Y >/dev/null 2>&1";
      if (std::system(command.c_str()) != 0) std::cerr << "blender failed: no binary FBX\n";
    }
    return dir;
  }();
  return folder;
}

std::filesystem::path SamplePath(const Sample& sample) {
  if (sample.scene) return SceneFolder() / sample.path;
  return std::filesystem::path(MOCAPDB_SHARED_DATA) / "samples" / sample.path;
}

void BM_Parse(benchmark::State& state) {
  const Sample& sample = kSamples[state.range(0)];
  const std::filesystem::path path = SamplePath(sample);
  Result<std::string> bytes = ReadFileBytes(path);
  if (!bytes.ok()) {
    state.SkipWithError(std::string(bytes.status().message()).c_str());
    return;
  }
  int64_t frames = 0;
  for (auto _ : state) {
    Result<Motion> motion = ParseMotion(*bytes, path);
    if (!motion.ok()) {
      state.SkipWithError(std::string(motion.status().message()).c_str());
      return;
    }
    frames = motion->frame_count;
    benchmark::DoNotOptimize(motion->positions.data());
  }
  state.SetLabel(sample.label);
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(bytes->size()));
  state.counters["frames_per_second"] = benchmark::Counter(
      static_cast<double>(frames), benchmark::Counter::kIsIterationInvariantRate);
}
constexpr int kFirstScene = 6;
BENCHMARK(BM_Parse)->DenseRange(0, kFirstScene - 1)->Unit(benchmark::kMillisecond);
// The parse of a scene runs in the helper process, whose CPU time this process does not see: the
// scene runs, and the BVH baseline beside them, are timed by the wall clock.
BENCHMARK(BM_Parse)
    ->Arg(0)
    ->DenseRange(kFirstScene, static_cast<int>(std::size(kSamples)) - 1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// ParseScene in this process: assimp's parse and the sampling, without the helper process.
void BM_ParseScene(benchmark::State& state) {
  const Sample& sample = kSamples[state.range(0)];
  Result<std::string> bytes = ReadFileBytes(SamplePath(sample));
  if (!bytes.ok()) {
    state.SkipWithError(std::string(bytes.status().message()).c_str());
    return;
  }
  const std::string source = SamplePath(sample).string();
  for (auto _ : state) {
    Result<std::vector<Motion>> motions = ParseScene(*bytes, source);
    if (!motions.ok()) {
      state.SkipWithError(std::string(motions.status().message()).c_str());
      return;
    }
    benchmark::DoNotOptimize(motions->front().positions.data());
  }
  state.SetLabel(std::string(sample.label) + ", in process");
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations()) *
                          static_cast<int64_t>(bytes->size()));
}
BENCHMARK(BM_ParseScene)
    ->DenseRange(kFirstScene, static_cast<int>(std::size(kSamples)) - 1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mocapdb

BENCHMARK_MAIN();
