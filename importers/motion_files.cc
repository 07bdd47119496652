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

#include "importers/asf_amc_reader.h"
#include "importers/assimp_reader.h"
#include "importers/bvh_reader.h"
#include "importers/c3d_reader.h"
#include "importers/clean_name.h"
#include "importers/internal/scene_format.h"
#include "importers/trc_reader.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;

constexpr std::string_view kMotionExtensions[] = {".bvh", ".amc",  ".c3d", ".trc",
                                                  ".fbx", ".gltf", ".glb", ".dae"};
constexpr size_t kSniffBytes = 4096;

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

namespace {

bool IsBlankChar(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
}

std::string_view TrimText(std::string_view s) {
  while (!s.empty() && IsBlankChar(s.front())) s.remove_prefix(1);
  while (!s.empty() && IsBlankChar(s.back())) s.remove_suffix(1);
  return s;
}

// The first two lines of the head that are neither blank nor '#' comments, trimmed.
std::vector<std::string_view> FirstTextLines(std::string_view head, size_t wanted) {
  std::vector<std::string_view> lines;
  while (!head.empty() && lines.size() < wanted) {
    const size_t end = head.find('\n');
    const std::string_view line = TrimText(head.substr(0, end));
    if (!line.empty() && line.front() != '#') lines.push_back(line);
    if (end == std::string_view::npos) break;
    head.remove_prefix(end + 1);
  }
  return lines;
}

std::string FirstWordLower(std::string_view line) {
  size_t end = 0;
  while (end < line.size() && !IsBlankChar(line[end])) ++end;
  return Lower(std::string(line.substr(0, end)));
}

bool IsC3dHeader(std::string_view bytes) {
  if (bytes.size() < 512 || static_cast<unsigned char>(bytes[1]) != 0x50) return false;
  const size_t block = static_cast<unsigned char>(bytes[0]);
  if (block < 2) return false;
  const size_t processor_at = (block - 1) * 512 + 3;
  if (processor_at >= bytes.size()) return false;
  const auto processor = static_cast<unsigned char>(bytes[processor_at]);
  return processor >= 84 && processor <= 86;
}

}  // namespace

std::string_view MotionFormatName(MotionFormat format) {
  switch (format) {
    case MotionFormat::kBvh:
      return "bvh";
    case MotionFormat::kAsfAmc:
      return "asf/amc";
    case MotionFormat::kC3d:
      return "c3d";
    case MotionFormat::kTrc:
      return "trc";
    case MotionFormat::kAsf:
      return "asf";
    case MotionFormat::kFbx:
      return "fbx";
    case MotionFormat::kGltf:
      return "gltf";
    case MotionFormat::kCollada:
      return "collada";
    case MotionFormat::kUnknown:
      break;
  }
  return "unknown";
}

MotionFormat DetectFormat(std::string_view bytes, const fs::path& path) {
  // Text formats first: each needs a keyword at the start, while the C3D test looks at two
  // bytes and one byte further on, which a long text could match by chance.
  const std::string_view scene = internal::SceneFormatOf(bytes);
  if (scene == "fbx") return MotionFormat::kFbx;
  if (scene == "gltf") return MotionFormat::kGltf;
  if (scene == "collada") return MotionFormat::kCollada;
  std::string_view head = bytes.substr(0, kSniffBytes);
  if (head.substr(0, 3) == "\xEF\xBB\xBF") head.remove_prefix(3);
  size_t i = 0;
  while (i < head.size() && IsBlankChar(head[i])) ++i;
  const std::string_view text = head.substr(i);
  constexpr std::string_view kHierarchy = "hierarchy";
  std::string first = Lower(std::string(text.substr(0, kHierarchy.size() + 1)));
  if (first.substr(0, kHierarchy.size()) == kHierarchy &&
      (first.size() == kHierarchy.size() ||
       std::isspace(static_cast<unsigned char>(first.back())))) {
    return MotionFormat::kBvh;
  }
  if (text.substr(0, 12) == "PathFileType") return MotionFormat::kTrc;
  const std::vector<std::string_view> lines = FirstTextLines(text, 2);
  if (!lines.empty()) {
    const std::string word = FirstWordLower(lines[0]);
    for (std::string_view keyword :
         {":version", ":name", ":units", ":documentation", ":root", ":bonedata", ":hierarchy"}) {
      if (word == keyword) return MotionFormat::kAsf;
    }
    if (word == ":fully-specified" || word == ":degrees" || word == ":radians") {
      return MotionFormat::kAsfAmc;
    }
    const bool number =
        std::all_of(word.begin(), word.end(), [](char c) { return c >= '0' && c <= '9'; });
    if (!word.empty() && number && word.size() == lines[0].size() && lines.size() == 2 &&
        FirstWordLower(lines[1]) == "root") {
      return MotionFormat::kAsfAmc;
    }
  }
  if (IsC3dHeader(bytes)) return MotionFormat::kC3d;
  const std::string ext = Lower(path.extension().string());
  if (ext == ".bvh") return MotionFormat::kBvh;
  if (ext == ".amc") return MotionFormat::kAsfAmc;
  if (ext == ".c3d") return MotionFormat::kC3d;
  if (ext == ".trc") return MotionFormat::kTrc;
  if (ext == ".asf") return MotionFormat::kAsf;
  if (ext == ".fbx") return MotionFormat::kFbx;
  if (ext == ".gltf" || ext == ".glb") return MotionFormat::kGltf;
  if (ext == ".dae") return MotionFormat::kCollada;
  return MotionFormat::kUnknown;
}

Result<fs::path> FindAsfForAmc(const fs::path& amc, const ParseOptions& options) {
  std::error_code ec;
  if (!options.asf.empty()) {
    if (!fs::is_regular_file(options.asf, ec)) {
      return Status::NotFound(options.asf.string(), "no such ASF skeleton file");
    }
    return options.asf;
  }
  const fs::path folder = amc.parent_path().empty() ? fs::path(".") : amc.parent_path();
  std::vector<fs::path> asfs;
  fs::directory_iterator it(folder, ec);
  for (const fs::directory_iterator end; !ec && it != end; it.increment(ec)) {
    std::error_code file_ec;
    if (Lower(it->path().extension().string()) == ".asf" && it->is_regular_file(file_ec)) {
      asfs.push_back(it->path());
    }
  }
  if (ec) return Status::IOError(folder.string(), ec.message());
  std::sort(asfs.begin(), asfs.end());
  const std::string stem = amc.stem().string();
  std::vector<std::string> tried = {stem + ".asf"};
  const size_t underscore = stem.find('_');
  if (underscore != std::string::npos && underscore > 0) {
    tried.push_back(stem.substr(0, underscore) + ".asf");
  }
  for (const std::string& want : tried) {
    const std::string want_stem = fs::path(want).stem().string();
    for (const fs::path& p : asfs) {
      if (p.stem().string() == want_stem) return p;
    }
  }
  if (asfs.size() == 1) return asfs[0];
  std::string list;
  for (const std::string& t : tried) list += (list.empty() ? "" : ", ") + t;
  return Status::NotFound(amc.string(), "no ASF skeleton found (tried " + list +
                                            "; the folder holds " + std::to_string(asfs.size()) +
                                            " .asf files); name one with --asf");
}

namespace {

bool IsSceneFormat(MotionFormat format) {
  return format == MotionFormat::kFbx || format == MotionFormat::kGltf ||
         format == MotionFormat::kCollada;
}

// A scene file's motions, parsed in the helper process (isolated_parse.h), names cleaned.
Result<std::vector<Motion>> ParseSceneFile(std::string_view bytes, const fs::path& path,
                                           const ParseOptions& options) {
  const std::string source = path.string();
  const SceneParseOptions scene{.frame_rate_hz = options.scene_fps,
                                .external_files = options.scene_external_files};
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<Motion> motions,
                           ParseSceneIsolated(bytes, source, scene, options.isolation));
  for (Motion& m : motions) CleanNames(&m);
  return motions;
}

// The motion options.animation names among a scene's (ParseMotion's contract).
Result<Motion> ChooseAnimation(std::vector<Motion> motions, const fs::path& path,
                               const ParseOptions& options) {
  if (motions.size() == 1) return std::move(motions.front());
  const std::string stem = path.stem().string();
  std::string names;
  for (size_t i = 0; i < motions.size(); ++i) {
    const std::string animation = motions[i].name.substr(stem.size() + 1);
    if (!options.animation.empty() &&
        (animation == options.animation || std::to_string(i) == options.animation)) {
      return std::move(motions[i]);
    }
    names += (i == 0 ? "" : ", ") + animation;
  }
  if (!options.animation.empty()) {
    return Status::NotFound(
        path.string(), "no animation '" + options.animation + "' (the file holds " + names + ")");
  }
  return Status::InvalidArgument(path.string(), "holds " + std::to_string(motions.size()) +
                                                    " animations (" + names +
                                                    "); choose one with --animation NAME");
}

}  // namespace

Result<std::vector<Motion>> ParseMotions(std::string_view bytes, const fs::path& path,
                                         const ParseOptions& options) {
  if (IsSceneFormat(DetectFormat(bytes, path))) return ParseSceneFile(bytes, path, options);
  MOCAPDB_ASSIGN_OR_RETURN(Motion motion, ParseMotion(bytes, path, options));
  std::vector<Motion> motions;
  motions.push_back(std::move(motion));
  return motions;
}

Result<Motion> ParseMotion(std::string_view bytes, const fs::path& path,
                           const ParseOptions& options) {
  Result<Motion> motion = Status::Internal(path.string(), "no parser ran");
  switch (DetectFormat(bytes, path)) {
    case MotionFormat::kFbx:
    case MotionFormat::kGltf:
    case MotionFormat::kCollada: {
      MOCAPDB_ASSIGN_OR_RETURN(std::vector<Motion> motions, ParseSceneFile(bytes, path, options));
      return ChooseAnimation(std::move(motions), path, options);
    }
    case MotionFormat::kBvh:
      motion = ParseBvh(bytes, path.string());
      break;
    case MotionFormat::kC3d:
      motion = ParseC3d(bytes, path.string());
      break;
    case MotionFormat::kTrc:
      motion = ParseTrc(bytes, path.string());
      break;
    case MotionFormat::kAsfAmc: {
      MOCAPDB_ASSIGN_OR_RETURN(const fs::path asf_path, FindAsfForAmc(path, options));
      MOCAPDB_ASSIGN_OR_RETURN(const std::string asf_bytes, ReadFileBytes(asf_path));
      MOCAPDB_ASSIGN_OR_RETURN(const AsfSkeleton asf, ParseAsf(asf_bytes, asf_path.string()));
      motion = ParseAmc(bytes, path.string(), asf, AmcOptions{.frame_rate_hz = options.amc_fps});
      break;
    }
    case MotionFormat::kAsf:
      return Status::NotSupported(
          path.string(), "an ASF skeleton, not a motion: import the .amc files that use it");
    case MotionFormat::kUnknown:
      return Status::NotSupported(
          path.string(),
          "unrecognised motion format (supported: BVH, ASF/AMC, C3D, TRC, FBX, "
          "glTF, Collada)");
  }
  if (!motion.ok()) return motion;
  motion->name = path.stem().string();
  motion->source = path.string();
  CleanNames(&*motion);
  return motion;
}

Result<Motion> ReadMotionFile(const fs::path& path, const ParseOptions& options) {
  MOCAPDB_ASSIGN_OR_RETURN(std::string bytes, ReadFileBytes(path));
  return ParseMotion(bytes, path, options);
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
