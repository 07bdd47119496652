// libFuzzer target: importers/labels.h on user text. The input is split at its first two '\n':
// a --labels pattern, a file stem, and the rest as the content of a sidecar NAME.json (written
// to a private temporary folder, read by ReadSidecarLabels). Both must return labels or
// InvalidArgument, never crash or hang; labels from a pattern must be non-empty keys of the
// pattern with non-empty values that appear in the stem. Seeds: fuzz/corpus/labels.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <string_view>

#include "importers/labels.h"

namespace {

const std::filesystem::path& Folder() {
  static const std::filesystem::path folder = [] {
    std::filesystem::path p = std::filesystem::temp_directory_path() /
                              ("mocapdb_labels_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(p / "cfg");
    // A label list, so that integer sidecar values resolve through it.
    std::ofstream(p / "cfg" / "content_label.txt") << "dataset-1_walk\ndataset-1_run\nbow\n";
    return p;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const size_t first = input.find('\n');
  const std::string_view pattern = input.substr(0, first);
  std::string_view stem, sidecar;
  if (first != std::string_view::npos) {
    const size_t second = input.find('\n', first + 1);
    stem = input.substr(
        first + 1, second == std::string_view::npos ? std::string_view::npos : second - first - 1);
    if (second != std::string_view::npos) sidecar = input.substr(second + 1);
  }

  mocapdb::Result<mocapdb::Labels> labels = mocapdb::LabelsFromPattern(pattern, stem);
  if (labels.ok()) {
    for (const auto& [key, value] : *labels) {
      if (key.empty() || value.empty()) std::abort();
      if (pattern.find("{" + key + "}") == std::string_view::npos) std::abort();
      if (stem.find(value) == std::string_view::npos) std::abort();
    }
  } else if (!labels.status().IsInvalidArgument()) {
    std::abort();
  }

  const std::filesystem::path motion = Folder() / "take.bvh";
  {
    std::ofstream out(Folder() / "take.json", std::ios::binary | std::ios::trunc);
    out.write(sidecar.data(), static_cast<std::streamsize>(sidecar.size()));
  }
  mocapdb::Result<std::optional<mocapdb::SidecarLabels>> read =
      mocapdb::ReadSidecarLabels(motion, labels.ok() ? *labels : mocapdb::Labels{});
  if (read.ok()) {
    if (!read->has_value()) std::abort();  // the file exists
  } else if (!read.status().IsInvalidArgument()) {
    std::abort();
  }
  return 0;
}
