// serve_load_bench: `mocapdb serve` under many users at once (issue 22), on the loopback, on an
// archive of the 174 Bandai clips imported into a temporary folder (MOCAPDB_SHARED_DATA).
//
// Runs, in one process and one server, three phases (idle and slow alternating in 5 rounds):
//   idle     1 client listing (GET /api/motions?limit=50) for --idle-seconds: the baseline;
//   slow     the same listing client while 2 clients run slow partial DTW queries (every motion
//            scored, exact) for --slow-seconds: the listings' p95 over the idle p95 is the
//            ratio the issue bounds by 10 (a slow query must not hold up another user's page);
//   mixed    --clients clients (32) for --seconds (60): 3 of every 8 list, 3 run top-10 whole
//            queries of a random stored motion (A-LTK or DTW), 1 a partial A-LTK query of a
//            random 60-frame range, 1 uploads a random Bandai file and runs a top-10 query
//            with it.
// Prints per kind: requests, failures, answers at a documented limit (503 with the busy or
// time-limit message), p50 / p95 / p99 latency in ms; the throughput; the server's RSS after
// start, after the idle phase and after the mixed phase (/proc/PID/status VmRSS). Timing is
// reported, not asserted, unless --check: then it exits 1 when any request failed (other than
// at a documented limit), when the slow/idle ratio of the listings' p95 exceeds 10, or when the
// RSS at the end of the mixed phase exceeds 1.25x that half-way through it (the caches fill
// in the first half; memory must not keep growing).
//
//   build-rel/bench/serve_load_bench --mocapdb build-rel/cli/mocapdb [--clients 32]
//       [--seconds 60] [--idle-seconds 5] [--slow-seconds 10] [--check]
//
// The server runs with its defaults (2 query sessions, 2 browse sessions, a 30 s limit).
#include <fcntl.h>
#include <httplib.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace {

using Clock = std::chrono::steady_clock;
using nlohmann::json;

struct Samples {
  std::vector<double> ms;
  int failures = 0;
  int limited = 0;
  int retried = 0;  // sent again after a closed keep-alive connection (then answered or failed)
  std::vector<std::string> failure_examples;
};

double Percentile(std::vector<double> v, double p) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t i = std::min(v.size() - 1, static_cast<size_t>(p * (v.size() - 1) + 0.5));
  return v[i];
}

std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

long RssKb(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) return std::atol(line.c_str() + 6);
  }
  return -1;
}

int Run(const std::string& command) {
  const int status = std::system(command.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

const char* Flag(int argc, char** argv, const char* name, const char* fallback) {
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::string(argv[i]) == name) return argv[i + 1];
  }
  return fallback;
}

bool HasFlag(int argc, char** argv, const char* name) {
  for (int i = 1; i < argc; ++i) {
    if (std::string(argv[i]) == name) return true;
  }
  return false;
}

// A documented limit: 503 with the pool's busy message or the time limit's.
bool AtLimit(const httplib::Result& r) {
  if (!r || r->status != 503) return false;
  return r->body.find("stayed busy until the request's time limit") != std::string::npos ||
         r->body.find("cancelled after this server's limit") != std::string::npos;
}

struct Motion {
  int64_t id;
  int frames;
};

class Load {
 public:
  Load(int port, std::vector<Motion> motions, std::vector<std::filesystem::path> files)
      : port_(port), motions_(std::move(motions)), files_(std::move(files)) {
    for (const Motion& m : motions_) {
      if (m.frames >= 60) long_motions_.push_back(m);
    }
  }

  // One request of `kind` on `client`; its latency and outcome go to `samples`.
  void Request(const std::string& kind, httplib::Client& client, std::mt19937& rng,
               Samples* samples) {
    // Partial queries take 60 frames (or up to 200) of a motion at least that long.
    const bool partial = kind == "partial" || kind == "slow-partial";
    const std::vector<Motion>& pick = partial ? long_motions_ : motions_;
    const Motion& m = pick[rng() % pick.size()];
    const auto start = Clock::now();
    httplib::Result r(nullptr, httplib::Error::Unknown);
    bool retried = false;
  again:
    if (kind == "listing") {
      r = client.Get("/api/motions?limit=50&offset=" + std::to_string(rng() % 100));
    } else if (kind == "top-10") {
      const char* measure = rng() % 2 ? "altk" : "dtw";
      r = client.Post("/api/query",
                      json({{"query", {{"id", m.id}}}, {"k", 10}, {"measure", measure}}).dump(),
                      "application/json");
    } else if (kind == "partial") {
      const int first = static_cast<int>(rng() % std::max(1, m.frames - 60));
      const std::string frames = std::to_string(first) + ":" + std::to_string(first + 59);
      r = client.Post(
          "/api/query",
          json({{"query", {{"id", m.id}}}, {"k", 10}, {"partial", true}, {"frames", frames}})
              .dump(),
          "application/json");
    } else if (kind == "slow-partial") {
      // Every motion scored by the whole-length partial DTW: the slowest ordinary request.
      r = client.Post("/api/query",
                      json({{"query", {{"id", m.id}}},
                            {"k", 10},
                            {"partial", true},
                            {"exact", true},
                            {"measure", "dtw"},
                            {"frames", "0:" + std::to_string(std::min(m.frames, 200) - 1)}})
                          .dump(),
                      "application/json");
    } else {  // upload, then a top-10 query with it
      const std::filesystem::path& file = files_[rng() % files_.size()];
      r = client.Post("/api/uploads?name=" + file.filename().string(), Read(file),
                      "application/octet-stream");
      if (r && r->status == 200) {
        const std::string u = json::parse(r->body)["upload"];
        r = client.Post("/api/query", json({{"query", {{"upload", u}}}, {"k", 10}}).dump(),
                        "application/json");
      }
    }
    // A keep-alive connection the server closed as the next request left (no HTTP answer at
    // all): sent once more on a new connection, as browsers do; counted.
    if (!r && !retried) {
      retried = true;
      goto again;
    }
    const double ms = std::chrono::duration<double, std::milli>(Clock::now() - start).count();
    std::lock_guard<std::mutex> lock(mu_);
    samples->ms.push_back(ms);
    samples->retried += retried ? 1 : 0;
    if (r && r->status == 200) return;
    if (AtLimit(r)) {
      ++samples->limited;
      return;
    }
    ++samples->failures;
    if (samples->failure_examples.size() < 3) {
      samples->failure_examples.push_back(r ? std::to_string(r->status) + " " +
                                                  r->body.substr(0, 200)
                                            : httplib::to_string(r.error()));
    }
  }

  // Runs clients[i] doing kinds[i] until `seconds` pass; returns samples per kind.
  std::map<std::string, Samples> Phase(const std::vector<std::string>& kinds, double seconds) {
    std::map<std::string, Samples> out;
    for (const std::string& k : kinds) out[k];
    const auto end = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double>(seconds));
    std::vector<std::thread> threads;
    for (size_t i = 0; i < kinds.size(); ++i) {
      threads.emplace_back([&, i] {
        httplib::Client client("127.0.0.1", port_);
        client.set_keep_alive(true);
        client.set_tcp_nodelay(true);
        client.set_read_timeout(120, 0);
        std::mt19937 rng(static_cast<unsigned>(1000 + i));
        while (Clock::now() < end) Request(kinds[i], client, rng, &out[kinds[i]]);
      });
    }
    for (std::thread& t : threads) t.join();
    return out;
  }

 private:
  int port_;
  std::vector<Motion> motions_, long_motions_;
  std::vector<std::filesystem::path> files_;
  std::mutex mu_;
};

void Merge(Samples* into, const Samples& from) {
  into->ms.insert(into->ms.end(), from.ms.begin(), from.ms.end());
  into->failures += from.failures;
  into->limited += from.limited;
  into->retried += from.retried;
  for (const std::string& e : from.failure_examples) {
    if (into->failure_examples.size() < 3) into->failure_examples.push_back(e);
  }
}

void Print(const char* phase, const std::map<std::string, Samples>& samples, double seconds) {
  size_t total = 0;
  for (const auto& [kind, s] : samples) {
    std::printf(
        "%-7s %-12s %6zu requests %3d failed %3d at a limit %3d resent  p50 %7.1f  p95 %7.1f  "
        "p99 %7.1f ms\n",
        phase, kind.c_str(), s.ms.size(), s.failures, s.limited, s.retried, Percentile(s.ms, 0.5),
        Percentile(s.ms, 0.95), Percentile(s.ms, 0.99));
    for (const std::string& e : s.failure_examples) std::printf("        failure: %s\n", e.c_str());
    total += s.ms.size();
  }
  std::printf("%-7s throughput %.1f requests/s\n", phase, total / seconds);
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);  // figures appear as each phase ends
  const std::string mocapdb = Flag(argc, argv, "--mocapdb", "");
  const int clients = std::atoi(Flag(argc, argv, "--clients", "32"));
  const double seconds = std::atof(Flag(argc, argv, "--seconds", "60"));
  const double idle_seconds = std::atof(Flag(argc, argv, "--idle-seconds", "5"));
  const double slow_seconds = std::atof(Flag(argc, argv, "--slow-seconds", "10"));
  const bool check = HasFlag(argc, argv, "--check");
  const std::filesystem::path bandai =
      std::filesystem::path(MOCAPDB_SHARED_DATA) / "bandai-namco-1" / "data";
  if (mocapdb.empty() || clients < 8) {
    std::fprintf(stderr,
                 "usage: serve_load_bench --mocapdb PATH [--clients N>=8] [--seconds S] "
                 "[--idle-seconds S] [--slow-seconds S] [--check]\n");
    return 2;
  }
  if (!std::filesystem::exists(bandai)) {
    std::printf("skipped: %s not found\n", bandai.c_str());
    return check ? 1 : 0;
  }
  char tmpl[] = "/tmp/mocapdb-serve-load.XXXXXX";
  const std::filesystem::path dir = mkdtemp(tmpl);
  const std::string db = (dir / "bandai.mocapdb").string();
  const auto import_start = Clock::now();
  if (Run(Quote(mocapdb) + " import " + Quote(db) + " " + Quote(bandai.string()) +
          " --labels '{dataset}_{content}_{style}_{take}' >/dev/null") != 0 ||
      Run(Quote(mocapdb) + " reindex " + Quote(db) + " >/dev/null") != 0) {
    std::fprintf(stderr, "serve_load_bench: import into %s failed\n", db.c_str());
    return 1;
  }
  std::printf("archive: 174 Bandai clips imported and indexed in %.1f s\n",
              std::chrono::duration<double>(Clock::now() - import_start).count());
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::directory_iterator(bandai)) {
    if (e.path().extension() == ".bvh") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());

  const std::string log = (dir / "serve.log").string();
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 2, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> args = {mocapdb, "serve", db, "--port", "0", "--no-request-log"};
  std::vector<char*> argv_c;
  for (std::string& a : args) argv_c.push_back(a.data());
  argv_c.push_back(nullptr);
  pid_t pid = -1;
  posix_spawn(&pid, argv_c[0], &actions, nullptr, argv_c.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  int port = 0;
  for (int i = 0; i < 600 && port == 0; ++i) {
    const std::string text = Read(log);
    const size_t at = text.find("http://127.0.0.1:");
    if (at != std::string::npos) port = std::atoi(text.c_str() + at + 17);
    if (port == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (port == 0) {
    std::fprintf(stderr, "serve_load_bench: the server did not start: %s\n", Read(log).c_str());
    kill(pid, SIGTERM);
    return 1;
  }
  const long rss_start = RssKb(pid);

  std::vector<Motion> motions;
  {
    httplib::Client client("127.0.0.1", port);
    auto r = client.Get("/api/motions");
    if (!r || r->status != 200) {
      std::fprintf(stderr, "serve_load_bench: listing failed\n");
      kill(pid, SIGTERM);
      return 1;
    }
    const json listing = json::parse(r->body);
    for (const json& m : listing["motions"]) {
      motions.push_back({m["id"].get<int64_t>(), m["frames"].get<int>()});
    }
  }
  Load load(port, motions, files);
  std::printf(
      "server: pid %d, port %d, %zu motions; %d clients; machine shared with other "
      "builds (ratios are from this run)\n",
      pid, port, motions.size(), clients);

  // Idle and slow alternate in 5 rounds, so that the machine's other load weighs on both alike.
  std::map<std::string, Samples> idle, slow;
  long rss_idle = 0;
  for (int round = 0; round < 5; ++round) {
    for (auto& [kind, s] : load.Phase({"listing"}, idle_seconds / 5)) Merge(&idle[kind], s);
    if (round == 0) rss_idle = RssKb(pid);
    for (auto& [kind, s] :
         load.Phase({"listing", "slow-partial", "slow-partial"}, slow_seconds / 5))
      Merge(&slow[kind], s);
  }
  Print("idle", idle, idle_seconds);
  Print("slow", slow, slow_seconds);
  const double idle_p95 = Percentile(idle.at("listing").ms, 0.95);
  const double slow_p95 = Percentile(slow.at("listing").ms, 0.95);
  const double ratio = idle_p95 > 0 ? slow_p95 / idle_p95 : 0;
  std::printf("listing p95 while slow partial queries run / idle: %.2f (%.2f ms / %.2f ms)\n",
              ratio, slow_p95, idle_p95);

  const char* pattern[8] = {"listing", "listing", "listing", "top-10",
                            "top-10",  "top-10",  "partial", "upload"};
  std::vector<std::string> kinds;
  for (int i = 0; i < clients; ++i) kinds.push_back(pattern[i % 8]);
  long rss_half = 0;
  std::thread sampler([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds / 2));
    rss_half = RssKb(pid);
  });
  const auto mixed = load.Phase(kinds, seconds);
  sampler.join();
  Print("mixed", mixed, seconds);
  const long rss_after = RssKb(pid);
  const double mixed_ratio = idle_p95 > 0 ? Percentile(mixed.at("listing").ms, 0.95) / idle_p95 : 0;
  std::printf("listing p95 in the mixed run / idle: %.2f\n", mixed_ratio);
  std::printf(
      "server RSS: %.1f MB after start, %.1f MB after idle, %.1f MB half-way through "
      "the mixed run, %.1f MB at its end\n",
      rss_start / 1024.0, rss_idle / 1024.0, rss_half / 1024.0, rss_after / 1024.0);

  kill(pid, SIGTERM);
  int status = 0;
  waitpid(pid, &status, 0);
  std::filesystem::remove_all(dir);
  int failures = 0;
  const std::map<std::string, Samples>* phases[] = {&idle, &slow, &mixed};
  for (const std::map<std::string, Samples>* phase : phases) {
    for (const auto& [kind, s] : *phase) failures += s.failures;
  }
  if (!check) return 0;
  bool ok = true;
  if (failures > 0) {
    std::printf("CHECK FAILED: %d failed requests\n", failures);
    ok = false;
  }
  if (ratio > 10) {
    std::printf("CHECK FAILED: listing p95 ratio %.2f > 10\n", ratio);
    ok = false;
  }
  // Bounded: the caches fill in the first half; the second half adds at most a quarter.
  if (rss_after > rss_half + rss_half / 4) {
    std::printf("CHECK FAILED: RSS grew from %ld kB half-way to %ld kB\n", rss_half, rss_after);
    ok = false;
  }
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::printf("CHECK FAILED: the server did not exit cleanly\n");
    ok = false;
  }
  std::printf("%s\n", ok ? "check: passed" : "check: FAILED");
  return ok ? 0 : 1;
}
