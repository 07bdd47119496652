// Import throughput per format (issue 6): ParseMotion on sample files of every format, the bytes
// read into memory first so that only parsing (and forward kinematics) is timed. Named runs
// BM_Parse/<file>: the CMU BVH 131_01 (the baseline of the others' ratio, measured in the same
// run), the CMU AMC 02_01 with its ASF (forward kinematics included), the C3D sample01 capture
// in Intel integer (Eb015pi) and DEC float (Eb015vr) encodings, mocap36 (OptiTrack), and the
// TRC T.trc. Counters: bytes_per_second (MB/s of file) and frames_per_second; the README gives
// each format's MB/s as a ratio to the BVH run of the same invocation. Figures, never pass/fail.
#include <benchmark/benchmark.h>

#include <filesystem>
#include <string>
#include <vector>

#include "importers/motion_files.h"

namespace mocapdb {
namespace {

struct Sample {
  const char* label;
  const char* path;  // under MOCAPDB_SHARED_DATA/samples
};

constexpr Sample kSamples[] = {
    {"bvh", "bvh/131_01.bvh"},
    {"amc", "asf_amc/02_01.amc"},
    {"c3d_intel_int", "c3d/C3DSamples/c3d.org/sample01/Eb015pi.c3d"},
    {"c3d_dec_float", "c3d/C3DSamples/c3d.org/sample01/Eb015vr.c3d"},
    {"c3d_optitrack", "c3d/C3DSamples/others/mocap36.c3d"},
    {"trc", "c3d/TRCSamples/MOTEK/T.trc"},
};

void BM_Parse(benchmark::State& state) {
  const Sample& sample = kSamples[state.range(0)];
  const std::filesystem::path path =
      std::filesystem::path(MOCAPDB_SHARED_DATA) / "samples" / sample.path;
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
BENCHMARK(BM_Parse)
    ->DenseRange(0, static_cast<int>(std::size(kSamples)) - 1)
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mocapdb

BENCHMARK_MAIN();
