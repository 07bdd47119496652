// Benchmarks of the BVH importer on the 174 Bandai Namco clips (about 40 MB), all read into
// memory first so that only parsing is timed. Named runs:
//   BM_ParseAndForwardKinematics  ParseBvh as importers use it (parse + world positions)
//   BM_ParseOnly                  ParseBvh with compute_positions = false
//   BM_ForwardKinematicsOnly      ComputeWorldPositions on already parsed clips
//   BM_NaiveBaseline              the baseline: std::istringstream, >> std::string for the
//                                 hierarchy, >> double for every frame value (no validation)
//   BM_SpeedupOverNaive           both parsers timed in turn in one loop; counter speedup =
//                                 naive time / ParseOnly time
// Counters: bytes_per_second (MB/s of BVH text) and frames_per_second. Figures, never pass/fail.
#include <benchmark/benchmark.h>

#include <chrono>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "importers/bvh_reader.h"
#include "importers/forward_kinematics.h"
#include "importers/motion_files.h"

namespace mocapdb {
namespace {

struct Corpus {
  std::vector<std::string> names;
  std::vector<std::string> texts;
  std::vector<Motion> parsed;  // without positions, for the FK-only run
  size_t bytes = 0;
  int64_t frames = 0;
};

const Corpus& LoadCorpus() {
  static const Corpus corpus = [] {
    Corpus c;
    const std::filesystem::path folder =
        std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1/data";
    Result<FoundFiles> found = FindMotionFiles({folder});
    if (!found.ok()) return c;
    for (const auto& path : found->motions) {
      Result<std::string> bytes = ReadFileBytes(path);
      if (!bytes.ok()) continue;
      Result<Motion> m = ParseBvh(*bytes, path.filename().string(), BvhParseOptions{false});
      if (!m.ok()) continue;
      c.bytes += bytes->size();
      c.frames += m->frame_count;
      c.names.push_back(path.filename().string());
      c.texts.push_back(std::move(*bytes));
      c.parsed.push_back(std::move(*m));
    }
    return c;
  }();
  return corpus;
}

bool SkipWithoutData(benchmark::State& state, const Corpus& c) {
  if (!c.texts.empty()) return false;
  state.SkipWithError("reference data not found under MOCAPDB_SHARED_DATA");
  for (auto _ : state) {
  }
  return true;
}

void SetCounters(benchmark::State& state, const Corpus& c) {
  state.SetBytesProcessed(static_cast<int64_t>(state.iterations() * c.bytes));
  state.counters["frames_per_second"] = benchmark::Counter(
      static_cast<double>(state.iterations() * c.frames), benchmark::Counter::kIsRate);
  state.counters["files"] = static_cast<double>(c.texts.size());
}

// The baseline: the obvious iostream parser. It trusts the file (no validation at all).
size_t NaiveParse(const std::string& text) {
  std::istringstream in(text);
  std::string token;
  size_t channels = 0;
  int frames = 0;
  while (in >> token) {
    if (token == "CHANNELS") {
      size_t n = 0;
      in >> n;
      channels += n;
    } else if (token == "Frames:") {
      in >> frames;
    } else if (token == "Time:") {
      double frame_time = 0;
      in >> frame_time;
      break;
    }
  }
  std::vector<double> values;
  values.reserve(channels * static_cast<size_t>(frames));
  double v = 0;
  while (in >> v) values.push_back(v);
  return values.size();
}

void BM_ParseAndForwardKinematics(benchmark::State& state) {
  const Corpus& c = LoadCorpus();
  if (SkipWithoutData(state, c)) return;
  for (auto _ : state) {
    for (size_t i = 0; i < c.texts.size(); ++i) {
      Result<Motion> m = ParseBvh(c.texts[i], c.names[i]);
      benchmark::DoNotOptimize(m);
    }
  }
  SetCounters(state, c);
}
BENCHMARK(BM_ParseAndForwardKinematics)->Unit(benchmark::kMillisecond);

void BM_ParseOnly(benchmark::State& state) {
  const Corpus& c = LoadCorpus();
  if (SkipWithoutData(state, c)) return;
  for (auto _ : state) {
    for (size_t i = 0; i < c.texts.size(); ++i) {
      Result<Motion> m = ParseBvh(c.texts[i], c.names[i], BvhParseOptions{false});
      benchmark::DoNotOptimize(m);
    }
  }
  SetCounters(state, c);
}
BENCHMARK(BM_ParseOnly)->Unit(benchmark::kMillisecond);

void BM_ForwardKinematicsOnly(benchmark::State& state) {
  const Corpus& c = LoadCorpus();
  if (SkipWithoutData(state, c)) return;
  for (auto _ : state) {
    for (const Motion& m : c.parsed) {
      PoseMatrix p = ComputeWorldPositions(m.skeleton, m.channels, m.frame_count);
      benchmark::DoNotOptimize(p.data());
    }
  }
  state.counters["frames_per_second"] = benchmark::Counter(
      static_cast<double>(state.iterations() * c.frames), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_ForwardKinematicsOnly)->Unit(benchmark::kMillisecond);

void BM_NaiveBaseline(benchmark::State& state) {
  const Corpus& c = LoadCorpus();
  if (SkipWithoutData(state, c)) return;
  for (auto _ : state) {
    for (const std::string& text : c.texts) benchmark::DoNotOptimize(NaiveParse(text));
  }
  SetCounters(state, c);
}
BENCHMARK(BM_NaiveBaseline)->Unit(benchmark::kMillisecond);

void BM_SpeedupOverNaive(benchmark::State& state) {
  const Corpus& c = LoadCorpus();
  if (SkipWithoutData(state, c)) return;
  using Clock = std::chrono::steady_clock;
  double naive_s = 0, fast_s = 0;
  for (auto _ : state) {
    const auto t0 = Clock::now();
    for (const std::string& text : c.texts) benchmark::DoNotOptimize(NaiveParse(text));
    const auto t1 = Clock::now();
    for (size_t i = 0; i < c.texts.size(); ++i) {
      Result<Motion> m = ParseBvh(c.texts[i], c.names[i], BvhParseOptions{false});
      benchmark::DoNotOptimize(m);
    }
    const auto t2 = Clock::now();
    naive_s += std::chrono::duration<double>(t1 - t0).count();
    fast_s += std::chrono::duration<double>(t2 - t1).count();
  }
  const double mb = static_cast<double>(state.iterations() * c.bytes) / 1e6;
  state.counters["naive_MB_per_s"] = mb / naive_s;
  state.counters["parse_MB_per_s"] = mb / fast_s;
  state.counters["speedup"] = naive_s / fast_s;
}
BENCHMARK(BM_SpeedupOverNaive)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace mocapdb

BENCHMARK_MAIN();
