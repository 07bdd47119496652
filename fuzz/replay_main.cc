// Replay driver for the fuzz targets in a build without libFuzzer (the GCC sanitizer build of
// scripts/test.sh, registered with CTest by fuzz/CMakeLists.txt): links with one target's
// LLVMFuzzerTestOneInput and feeds it every file of the given files and folders (recursive),
// each once as it is and then as `--mutants N` seeded mutants (fuzz/mutations.h), so that CI runs
// every target over its corpus and over fresh damage of the real files for a fixed number of
// runs, and a target that no longer compiles or crashes fails the test command.
//
// Usage: NAME_replay [--mutants N] [--ext .c3d,.trc] [--max-bytes B] PATH...
//   --ext keeps only files with those extensions (folders of ../shared/data hold other files);
//   --max-bytes skips larger files (default 4 MiB). Exits 1 when no input was found (a replay
//   that runs nothing must not pass), 2 on bad arguments; a finding aborts (sanitizer report).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "fuzz/mutations.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size);

namespace {

namespace fs = std::filesystem;

void Run(const std::string& bytes) {
  LLVMFuzzerTestOneInput(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

}  // namespace

int main(int argc, char** argv) {
  int mutants = 0;
  uintmax_t max_bytes = uintmax_t{4} << 20;
  std::set<std::string> extensions;
  std::vector<fs::path> inputs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if ((arg == "--mutants" || arg == "--ext" || arg == "--max-bytes") && i + 1 < argc) {
      const std::string value = argv[++i];
      if (arg == "--mutants") {
        mutants = std::stoi(value);
      } else if (arg == "--max-bytes") {
        max_bytes = std::stoull(value);
      } else {
        std::stringstream list(value);
        for (std::string e; std::getline(list, e, ',');) extensions.insert(e);
      }
    } else if (arg.starts_with("--")) {
      std::fprintf(stderr, "replay: unknown option %s\n", arg.c_str());
      return 2;
    } else {
      inputs.emplace_back(arg);
    }
  }
  std::vector<fs::path> files;
  auto keep = [&](const fs::path& p) {
    std::error_code ec;
    if (!fs::is_regular_file(p, ec) || fs::file_size(p, ec) > max_bytes) return;
    if (!extensions.empty() && extensions.count(p.extension().string()) == 0) return;
    files.push_back(p);
  };
  for (const fs::path& input : inputs) {
    std::error_code ec;
    if (fs::is_directory(input, ec)) {
      for (const auto& e : fs::recursive_directory_iterator(input, ec)) keep(e.path());
    } else {
      keep(input);
    }
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) {
    std::fprintf(stderr, "replay: no input found in the given paths\n");
    return 1;
  }
  const auto start = std::chrono::steady_clock::now();
  size_t runs = 0;
  for (const fs::path& file : files) {
    std::ifstream in(file, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    const std::string bytes = s.str();
    Run(bytes);
    ++runs;
    for (int k = 1; k <= mutants; ++k, ++runs) {
      std::string what;
      Run(mocapdb::fuzz::Mutate(bytes, static_cast<uint64_t>(k), &what));
    }
  }
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::printf("replay: %zu runs (%zu files, %d mutants each) in %.1f s\n", runs, files.size(),
              mutants, seconds);
  return 0;
}
