// Benchmarks of the archive (storage/archive.h) on the real data, ../shared/data/bandai-namco-1
// (174 BVH clips, about 36,000 frames). Figures only; nothing is asserted. Named runs:
//   BM_PutAll/sync:1        Put of all 174 parsed clips into a fresh archive, synchronous=NORMAL
//                           (the default) ...
//   BM_PutAll/sync:2        ... against synchronous=FULL, the baseline for that choice
//   BM_Load                 Load of one 1,000+ frame clip (skeleton, frames, labels) ...
//   BM_ParseBvh             ... against parsing the same clip's BVH text again (the baseline:
//                           what a program without an archive would do)
//   BM_List/filter:0|1      List of all motions / of "content = 'walk' AND frames > 100"
//   BM_ListIds/filter:1     the same filter, ids only
//   BM_ContentHash          ContentHash of the clip's file bytes (bytes/s)
// The archive lives in a temporary folder, removed at exit.
#include <benchmark/benchmark.h>
#include <sqlite3.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "importers/bvh_reader.h"
#include "storage/archive.h"
#include "storage/content_hash.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;

struct Clip {
  std::string bytes;
  Motion motion;
  std::string hash;
};

struct Data {
  std::vector<Clip> clips;
  size_t load_index = 0;  // a clip of 1,000+ frames
  fs::path dir;
  std::unique_ptr<Archive> archive;  // holds all clips
  int64_t load_id = 0;
};

Data* LoadData() {
  static Data* data = [] {
    auto* d = new Data;
    const fs::path folder = fs::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
    if (!fs::is_directory(folder)) return d;
    std::vector<fs::path> paths;
    for (const auto& entry : fs::directory_iterator(folder)) {
      if (entry.path().extension() == ".bvh") paths.push_back(entry.path());
    }
    std::sort(paths.begin(), paths.end());
    for (const fs::path& path : paths) {
      std::ifstream in(path, std::ios::binary);
      Clip clip;
      clip.bytes.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
      Result<Motion> motion = ParseBvh(clip.bytes, path.string());
      if (!motion.ok()) continue;
      clip.motion = std::move(motion).value();
      const std::string stem = path.stem().string();
      const size_t a = stem.find('_'), b = stem.find('_', a + 1), c = stem.find('_', b + 1);
      clip.motion.labels = {{"content", stem.substr(a + 1, b - a - 1)},
                            {"style", stem.substr(b + 1, c - b - 1)}};
      clip.hash = ContentHash(clip.bytes);
      d->clips.push_back(std::move(clip));
    }
    for (size_t i = 0; i < d->clips.size(); ++i) {
      if (d->clips[i].motion.frame_count >= 1000) {
        d->load_index = i;
        break;
      }
    }
    d->dir = fs::temp_directory_path() / ("mocapdb_archive_bench_" + std::to_string(::getpid()));
    fs::create_directories(d->dir);
    OpenOptions options;
    options.create_if_missing = true;
    Result<Archive> archive = Archive::Open(d->dir / "all.mocapdb", options);
    if (!archive.ok()) return d;
    d->archive = std::make_unique<Archive>(std::move(archive).value());
    for (size_t i = 0; i < d->clips.size(); ++i) {
      Result<PutResult> put = d->archive->Put(d->clips[i].motion, d->clips[i].hash);
      if (put.ok() && i == d->load_index) d->load_id = put->id;
    }
    return d;
  }();
  return data;
}

bool Ready(benchmark::State& state, const Data* data) {
  if (data->clips.empty() || data->archive == nullptr) {
    state.SkipWithError("reference data not found under MOCAPDB_SHARED_DATA");
    return false;
  }
  return true;
}

void BM_PutAll(benchmark::State& state) {
  Data* data = LoadData();
  if (!Ready(state, data)) return;
  const char* sync = state.range(0) == 2 ? "FULL" : "NORMAL";
  int64_t frames = 0;
  for (const Clip& clip : data->clips) frames += clip.motion.frame_count;
  int run = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const fs::path path = data->dir / ("put_" + std::to_string(run++) + ".mocapdb");
    OpenOptions options;
    options.create_if_missing = true;
    Result<Archive> archive = Archive::Open(path, options);
    if (!archive.ok()) {
      state.SkipWithError(archive.status().ToString().c_str());
      return;
    }
    sqlite3_exec(archive->raw_handle(), (std::string("PRAGMA synchronous = ") + sync).c_str(),
                 nullptr, nullptr, nullptr);
    state.ResumeTiming();
    for (const Clip& clip : data->clips) {
      Result<PutResult> put = archive->Put(clip.motion, clip.hash);
      benchmark::DoNotOptimize(put);
    }
    state.PauseTiming();
    archive = Status::Internal("bench", "closed");  // close before removing
    fs::remove(path);
    fs::remove(path.string() + "-wal");
    fs::remove(path.string() + "-shm");
    state.ResumeTiming();
  }
  state.SetItemsProcessed(state.iterations() * static_cast<int64_t>(data->clips.size()));
  state.counters["frames/s"] = benchmark::Counter(static_cast<double>(frames) * state.iterations(),
                                                  benchmark::Counter::kIsRate);
}
BENCHMARK(BM_PutAll)->ArgName("sync")->Arg(1)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime();

void BM_Load(benchmark::State& state) {
  Data* data = LoadData();
  if (!Ready(state, data)) return;
  for (auto _ : state) {
    Result<Motion> motion = data->archive->Load(data->load_id);
    benchmark::DoNotOptimize(motion);
  }
  state.counters["frames"] = data->clips[data->load_index].motion.frame_count;
}
BENCHMARK(BM_Load)->Unit(benchmark::kMicrosecond);

void BM_ParseBvh(benchmark::State& state) {
  Data* data = LoadData();
  if (!Ready(state, data)) return;
  const Clip& clip = data->clips[data->load_index];
  for (auto _ : state) {
    Result<Motion> motion = ParseBvh(clip.bytes, "bench.bvh");
    benchmark::DoNotOptimize(motion);
  }
  state.counters["frames"] = clip.motion.frame_count;
}
BENCHMARK(BM_ParseBvh)->Unit(benchmark::kMicrosecond);

constexpr const char* kFilter = "content = 'walk' AND frames > 100";

void BM_List(benchmark::State& state) {
  Data* data = LoadData();
  if (!Ready(state, data)) return;
  const char* where = state.range(0) ? kFilter : "";
  size_t results = 0;
  for (auto _ : state) {
    Result<std::vector<MotionInfo>> infos = data->archive->List(where);
    results = infos.ok() ? infos->size() : 0;
    benchmark::DoNotOptimize(infos);
  }
  state.counters["results"] = static_cast<double>(results);
}
BENCHMARK(BM_List)->ArgName("filter")->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_ListIds(benchmark::State& state) {
  Data* data = LoadData();
  if (!Ready(state, data)) return;
  for (auto _ : state) {
    Result<std::vector<int64_t>> ids = data->archive->ListIds(kFilter);
    benchmark::DoNotOptimize(ids);
  }
}
BENCHMARK(BM_ListIds)->ArgName("filter")->Arg(1)->Unit(benchmark::kMicrosecond);

void BM_ContentHash(benchmark::State& state) {
  Data* data = LoadData();
  if (!Ready(state, data)) return;
  const std::string& bytes = data->clips[data->load_index].bytes;
  for (auto _ : state) benchmark::DoNotOptimize(ContentHash(bytes));
  state.SetBytesProcessed(state.iterations() * static_cast<int64_t>(bytes.size()));
}
BENCHMARK(BM_ContentHash)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace mocapdb

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  mocapdb::Data* data = mocapdb::LoadData();
  data->archive.reset();
  if (!data->dir.empty()) {
    std::error_code ignored;
    std::filesystem::remove_all(data->dir, ignored);
  }
  return 0;
}
