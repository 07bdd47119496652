// Motion files on disk: see motion_files.h. POSIX open/read for ReadFileBytes (errno gives the
// reason); std::filesystem with error codes (never exceptions) for the directory walk.
#include "importers/motion_files.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstring>
#include <system_error>

#include "importers/bvh_reader.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kMotionExtensions[] = {".bvh"};

std::string Lower(std::string s) {
  for (char& c : s) {
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  }
  return s;
}

bool HasMotionExtension(const fs::path& path) {
  const std::string ext = Lower(path.extension().string());
  return std::find(std::begin(kMotionExtensions), std::end(kMotionExtensions), ext) !=
         std::end(kMotionExtensions);
}

bool IsJson(const fs::path& path) { return Lower(path.extension().string()) == ".json"; }

// True when NAME.<motion ext> (any letter case of the extension) sits beside NAME.json.
bool HasMotionBeside(const fs::path& sidecar) {
  const fs::path folder = sidecar.parent_path().empty() ? fs::path(".") : sidecar.parent_path();
  const std::string stem = sidecar.stem().string();
  std::error_code ec;
  for (std::string_view ext : kMotionExtensions) {
    if (fs::is_regular_file(folder / (stem + std::string(ext)), ec)) return true;
  }
  // Other letter cases of the extension ("WALK.BVH"): scan the folder.
  for (fs::directory_iterator it(folder, ec), end; !ec && it != end; it.increment(ec)) {
    const fs::path& p = it->path();
    if (p.stem().string() == stem && HasMotionExtension(p) && it->is_regular_file(ec)) return true;
  }
  return false;
}

void SortUnique(std::vector<fs::path>* paths) {
  std::sort(paths->begin(), paths->end());
  paths->erase(std::unique(paths->begin(), paths->end()), paths->end());
}

}  // namespace

Result<std::string> ReadFileBytes(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return Status::IOError(path.string(), std::strerror(errno));
  struct stat info;
  if (::fstat(fd, &info) != 0) {
    const int err = errno;
    ::close(fd);
    return Status::IOError(path.string(), std::strerror(err));
  }
  if (S_ISDIR(info.st_mode)) {
    ::close(fd);
    return Status::IOError(path.string(), std::strerror(EISDIR));
  }
  std::string bytes;
  if (info.st_size > 0) bytes.reserve(static_cast<size_t>(info.st_size));
  char buffer[1 << 16];
  while (true) {
    const ssize_t n = ::read(fd, buffer, sizeof(buffer));
    if (n == 0) break;
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      return Status::IOError(path.string(), std::strerror(err));
    }
    bytes.append(buffer, static_cast<size_t>(n));
  }
  ::close(fd);
  return bytes;
}

MotionFormat DetectFormat(std::string_view bytes, const fs::path& path) {
  if (bytes.substr(0, 3) == "\xEF\xBB\xBF") bytes.remove_prefix(3);
  size_t i = 0;
  while (i < bytes.size() && (bytes[i] == ' ' || bytes[i] == '\t' || bytes[i] == '\r' ||
                              bytes[i] == '\n' || bytes[i] == '\f' || bytes[i] == '\v')) {
    ++i;
  }
  constexpr std::string_view kHierarchy = "hierarchy";
  std::string head = Lower(std::string(bytes.substr(i, kHierarchy.size() + 1)));
  if (head.substr(0, kHierarchy.size()) == kHierarchy &&
      (head.size() == kHierarchy.size() || std::isspace(static_cast<unsigned char>(head.back())))) {
    return MotionFormat::kBvh;
  }
  if (Lower(path.extension().string()) == ".bvh") return MotionFormat::kBvh;
  return MotionFormat::kUnknown;
}

Result<Motion> ParseMotion(std::string_view bytes, const fs::path& path) {
  switch (DetectFormat(bytes, path)) {
    case MotionFormat::kBvh: {
      MOCAPDB_ASSIGN_OR_RETURN(Motion motion, ParseBvh(bytes, path.string()));
      motion.name = path.stem().string();
      motion.source = path.string();
      return motion;
    }
    case MotionFormat::kUnknown:
      break;
  }
  return Status::NotSupported(path.string(), "unrecognised motion format (supported: BVH)");
}

Result<Motion> ReadMotionFile(const fs::path& path) {
  MOCAPDB_ASSIGN_OR_RETURN(std::string bytes, ReadFileBytes(path));
  return ParseMotion(bytes, path);
}

Result<FoundFiles> FindMotionFiles(const std::vector<fs::path>& inputs) {
  FoundFiles found;
  std::vector<fs::path> sidecars;
  for (const fs::path& input : inputs) {
    std::error_code ec;
    const fs::file_status status = fs::status(input, ec);
    if (ec || !fs::exists(status)) {
      return Status::NotFound(input.string(), "no such file or folder");
    }
    if (!fs::is_directory(status)) {
      (IsJson(input) ? sidecars : found.motions).push_back(input);
      continue;
    }
    fs::recursive_directory_iterator it(input, fs::directory_options::none, ec);
    for (const fs::recursive_directory_iterator end; !ec && it != end; it.increment(ec)) {
      std::error_code file_ec;
      if (!it->is_regular_file(file_ec)) continue;
      const fs::path& p = it->path();
      if (HasMotionExtension(p)) {
        found.motions.push_back(p);
      } else if (IsJson(p)) {
        sidecars.push_back(p);
      }
    }
    if (ec) return Status::IOError(input.string(), ec.message());
  }
  for (const fs::path& sidecar : sidecars) {
    if (!HasMotionBeside(sidecar)) found.orphan_sidecars.push_back(sidecar);
  }
  SortUnique(&found.motions);
  SortUnique(&found.orphan_sidecars);
  return found;
}

}  // namespace mocapdb
