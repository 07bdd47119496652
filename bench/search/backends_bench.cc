// File: bench/search/backends_bench.cc
//
// SQLite against PostgreSQL in the same run (issue 17, "Measured"): the same archive of
// --motions perturbed copies of the 174 Bandai clips (bench/search/perturb.h, labels kept),
// stored in a SQLite file and in a PostgreSQL database, then for each backend:
//   import   the real import path (search::ImportFiles over written BVH files, as `mocapdb
//            import DIR` does), from one client, and into a second fresh archive from two
//            clients at once (each half of the files): motions/s of the wall time;
//   list     `list --where "content = 'walk' AND frames > 100"` (Archive::List): median ms;
//   query    top-10 A-LTK queries of stored motions (SearchSession::QueryStored) on a warm
//            session, coarse (the default pipeline) and exact: median and p95 ms;
//   clients  1, 2 and 4 clients, each its own connection and session, querying for --seconds:
//            queries/s in total.
// Figures only, never pass/fail. The server is the caller's: --postgres names an empty
// database whose role may create schemas (scripts/bench_postgres.sh starts a durable
// throwaway cluster, fsync on as in production, and runs this).
//
// Usage: backends_bench --postgres=URI [--motions=10000] [--queries=50] [--seconds=10]
//          [--dir=/tmp/mocapdb_backends_bench] [--seed=1]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include "bench/search/perturb.h"
#include "importers/bvh_writer.h"
#include "importers/labels.h"
#include "importers/motion_files.h"
#include "search/import_batch.h"
#include "search/search_session.h"
#include "storage/archive.h"

namespace {

namespace fs = std::filesystem;
using namespace mocapdb;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string postgres;
  int motions = 10000;
  int queries = 50;
  double seconds = 10;
  std::string dir = "/tmp/mocapdb_backends_bench";
  uint64_t seed = 1;
};

double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5))];
}

// Writes the archive's copies as BVH files named <content>_<style>_<i>.bvh; returns them.
std::vector<fs::path> WriteCopies(const Args& args) {
  std::vector<Motion> clips;
  auto found = FindMotionFiles({fs::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1/data"});
  if (!found.ok()) return {};
  for (const fs::path& file : found->motions) {
    auto m = ReadMotionFile(file);
    if (!m.ok()) continue;
    auto labels = LabelsFromPattern("{dataset}_{content}_{style}_{take}", file.stem().string());
    if (labels.ok()) m->labels = *labels;
    clips.push_back(std::move(m).value());
  }
  std::vector<fs::path> files;
  if (clips.empty()) return files;
  fs::create_directories(args.dir);
  for (int i = 0; i < args.motions; ++i) {
    const Motion& source = clips[i % clips.size()];
    const bench::Perturbed copy =
        bench::PerturbClip(source, {}, bench::SeedFor(args.seed, i), std::to_string(i));
    const std::string stem =
        source.labels.at("content") + "_" + source.labels.at("style") + "_" + std::to_string(i);
    files.push_back(fs::path(args.dir) / (stem + ".bvh"));
    std::ofstream(files.back(), std::ios::binary)
        << WriteBvh(copy.motion, 0, copy.motion.frame_count - 1);
  }
  return files;
}

Result<Archive> OpenFresh(const std::string& location) {
  OpenOptions options;
  options.create_if_missing = true;
  return Archive::Open(location, options);
}

// Imports `files` into `location` from `clients` concurrent clients (each its own connection,
// an equal share of the files). Returns motions/s of the wall time, or -1 on an error.
double Import(const std::string& location, const std::vector<fs::path>& files, int clients) {
  {
    Result<Archive> archive = OpenFresh(location);
    if (!archive.ok()) {
      std::fprintf(stderr, "%s\n", archive.status().ToString().c_str());
      return -1;
    }
    // The configuration first, as the first `mocapdb import` sets it.
    Result<search::CurrentConfig> config = search::EnsureCurrentConfiguration(&*archive, true);
    if (!config.ok()) return -1;
  }
  std::atomic<int64_t> stored{0};
  std::atomic<int> errors{0};
  const auto t0 = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      Result<Archive> archive = OpenFresh(location);
      if (!archive.ok()) {
        ++errors;
        return;
      }
      Result<search::CurrentConfig> config = search::EnsureCurrentConfiguration(&*archive, true);
      if (!config.ok()) {
        ++errors;
        return;
      }
      std::vector<fs::path> share;
      for (size_t i = c; i < files.size(); i += clients) share.push_back(files[i]);
      search::ImportBatchOptions options;
      options.labels_pattern = "{content}_{style}_{take}";
      options.sidecars = false;
      options.jobs = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
      for (const search::ImportedFile& file :
           search::ImportFiles(&*archive, *config, share, options, nullptr)) {
        if (file.status.ok()) {
          ++stored;
        } else {
          ++errors;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  const double wall = Seconds(t0, Clock::now());
  if (errors > 0) std::fprintf(stderr, "%s: %d import errors\n", location.c_str(), errors.load());
  return static_cast<double>(stored) / wall;
}

struct Latency {
  double median_ms = 0, p95_ms = 0;
};

Latency Queries(search::SearchSession* session, const std::vector<int64_t>& ids, bool exact) {
  search::QueryOptions options;
  options.exact = exact;
  std::vector<double> ms;
  for (int64_t id : ids) {
    const auto t0 = Clock::now();
    Result<search::SearchResult> r = session->QueryStored(id, -1, -1, options);
    ms.push_back(1e3 * Seconds(t0, Clock::now()));
    if (!r.ok())
      std::fprintf(stderr, "query %lld: %s\n", static_cast<long long>(id),
                   r.status().ToString().c_str());
  }
  return {Percentile(ms, 0.5), Percentile(ms, 0.95)};
}

// Queries per second from `clients` concurrent clients for `seconds`.
double Throughput(const std::string& location, const std::vector<int64_t>& ids, int clients,
                  double seconds) {
  std::atomic<int64_t> done{0};
  std::vector<std::thread> threads;
  const auto t0 = Clock::now();
  for (int c = 0; c < clients; ++c) {
    threads.emplace_back([&, c] {
      OpenOptions read;
      read.read_only = true;
      Result<Archive> archive = Archive::Open(location, read);
      if (!archive.ok()) return;
      search::SessionOptions session_options;
      session_options.writable = false;
      Result<search::SearchSession> session =
          search::SearchSession::Open(std::move(archive).value(), session_options);
      if (!session.ok()) return;
      search::QueryOptions options;
      options.threads = 1;  // one core per client: the clients are the parallelism here
      for (size_t i = c; Seconds(t0, Clock::now()) < seconds; i += clients) {
        if (session->QueryStored(ids[i % ids.size()], -1, -1, options).ok()) ++done;
      }
    });
  }
  for (std::thread& t : threads) t.join();
  return static_cast<double>(done) / Seconds(t0, Clock::now());
}

Args ParseArgs(int argc, char** argv) {
  Args args;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const auto value = [&](const char* flag) -> const char* {
      const size_t n = std::strlen(flag);
      return a.compare(0, n, flag) == 0 ? a.c_str() + n : nullptr;
    };
    if (const char* v = value("--postgres=")) args.postgres = v;
    if (const char* v = value("--motions=")) args.motions = std::atoi(v);
    if (const char* v = value("--queries=")) args.queries = std::atoi(v);
    if (const char* v = value("--seconds=")) args.seconds = std::atof(v);
    if (const char* v = value("--dir=")) args.dir = v;
    if (const char* v = value("--seed=")) args.seed = std::strtoull(v, nullptr, 10);
  }
  return args;
}

}  // namespace

int main(int argc, char** argv) {
  const Args args = ParseArgs(argc, argv);
  if (args.postgres.empty()) {
    std::fprintf(stderr,
                 "backends_bench: --postgres=URI of an empty database is required "
                 "(scripts/bench_postgres.sh runs it on a cluster of its own)\n");
    return 2;
  }
  std::printf("backends_bench: %d motions, %d queries, %.0f s per throughput run\n", args.motions,
              args.queries, args.seconds);
  const auto g0 = Clock::now();
  const std::vector<fs::path> files = WriteCopies(args);
  if (files.empty()) {
    std::fprintf(stderr, "backends_bench: no clips under %s\n", MOCAPDB_SHARED_DATA);
    return 1;
  }
  std::printf("wrote %zu BVH files in %.1f s (not timed below)\n", files.size(),
              Seconds(g0, Clock::now()));
  // Two archives per backend: one imported by one client, one by two at once.
  const std::string sqlite_one = (fs::path(args.dir) / "one.mocapdb").string();
  const std::string sqlite_two = (fs::path(args.dir) / "two.mocapdb").string();
  fs::remove(sqlite_one);
  fs::remove(sqlite_two);
  const auto database = [&](const std::string& name) {
    const size_t q = args.postgres.find('?');
    const size_t slash = args.postgres.find("///");
    if (slash != std::string::npos) {
      return args.postgres.substr(0, slash + 3) + name +
             (q == std::string::npos ? "" : args.postgres.substr(q));
    }
    return args.postgres + " dbname=" + name;
  };
  struct Backend {
    const char* name;
    std::string one, two;
  };
  const std::vector<Backend> backends = {
      {"sqlite", sqlite_one, sqlite_two},
      {"postgres", database("bench_one"), database("bench_two")}};
  std::printf("\n%-9s %12s %12s %9s %14s %14s %8s %8s %8s\n", "backend", "import 1c/s",
              "import 2c/s", "list ms", "coarse p50/95", "exact p50/95", "1c q/s", "2c q/s",
              "4c q/s");
  for (const Backend& b : backends) {
    const double one = Import(b.one, files, 1);
    const double two = Import(b.two, files, 2);
    OpenOptions read;
    read.read_only = true;
    Result<Archive> archive = Archive::Open(b.one, read);
    if (!archive.ok()) {
      std::fprintf(stderr, "%s\n", archive.status().ToString().c_str());
      return 1;
    }
    std::vector<double> list_ms;
    for (int i = 0; i < 20; ++i) {
      const auto t0 = Clock::now();
      Result<std::vector<MotionInfo>> listed = archive->List("content = 'walk' AND frames > 100");
      list_ms.push_back(1e3 * Seconds(t0, Clock::now()));
      if (!listed.ok()) std::fprintf(stderr, "%s\n", listed.status().ToString().c_str());
    }
    Result<std::vector<int64_t>> all = archive->ListIds("");
    if (!all.ok() || all->empty()) return 1;
    std::vector<int64_t> ids;
    for (int q = 0; q < args.queries; ++q) ids.push_back((*all)[(q * 7919) % all->size()]);
    search::SessionOptions session_options;
    session_options.writable = false;
    Result<search::SearchSession> session =
        search::SearchSession::Open(std::move(archive).value(), session_options);
    if (!session.ok()) {
      std::fprintf(stderr, "%s\n", session.status().ToString().c_str());
      return 1;
    }
    Queries(&*session, ids, false);  // warm the sequence cache
    const Latency coarse = Queries(&*session, ids, false);
    const Latency exact = Queries(
        &*session,
        std::vector<int64_t>(ids.begin(), ids.begin() + std::min<size_t>(ids.size(), 10)), true);
    const double q1 = Throughput(b.one, ids, 1, args.seconds);
    const double q2 = Throughput(b.one, ids, 2, args.seconds);
    const double q4 = Throughput(b.one, ids, 4, args.seconds);
    std::printf("%-9s %12.0f %12.0f %9.1f %6.1f/%-7.1f %6.0f/%-7.0f %8.1f %8.1f %8.1f\n", b.name,
                one, two, Percentile(list_ms, 0.5), coarse.median_ms, coarse.p95_ms,
                exact.median_ms, exact.p95_ms, q1, q2, q4);
    std::fflush(stdout);
  }
  for (const fs::path& f : files) fs::remove(f);
  return 0;
}
