// File: importers/motion_files.h
//
// Motion files on disk: reading bytes, telling formats apart, parsing any supported format and
// finding motion files (and orphan label sidecars) under files and folders. The one place in
// importers/ that touches the file system for motions; the parsers themselves take byte spans.
// Every function is stateless and thread-safe (concurrent calls only share the file system).
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(FoundFiles found, FindMotionFiles({"data/"}));
//   for (const auto& path : found.motions) {
//     MOCAPDB_ASSIGN_OR_RETURN(Motion motion, ReadMotionFile(path));
//   }
#ifndef MOCAPDB_IMPORTERS_MOTION_FILES_H_
#define MOCAPDB_IMPORTERS_MOTION_FILES_H_

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "importers/motion.h"
#include "importers/status.h"

namespace mocapdb {

// Returns the whole content of the file. IOError naming the path and the operating system's
// reason (strerror of errno, e.g. "No such file or directory") when it cannot be opened or read,
// or when it is a folder. Cost: one read of the file.
Result<std::string> ReadFileBytes(const std::filesystem::path& path);

// The motion formats this version can parse. Later: asf/amc, c3d, trc.
enum class MotionFormat { kUnknown, kBvh };

// Detects the format from the content first (BVH: first token "HIERARCHY", after an optional
// UTF-8 byte order mark and whitespace, any letter case), then from the extension (".bvh", any
// letter case) as a fallback. kUnknown when neither says. Never fails; O(1) in the size.
MotionFormat DetectFormat(std::string_view bytes, const std::filesystem::path& path);

// Parses bytes of any supported format (only BVH now). The Motion's name is the file stem and
// its source the path; messages name the path. NotSupported ("unrecognised motion format")
// when DetectFormat says kUnknown; otherwise the parser's errors (see bvh_reader.h).
Result<Motion> ParseMotion(std::string_view bytes, const std::filesystem::path& path);

// ReadFileBytes followed by ParseMotion.
Result<Motion> ReadMotionFile(const std::filesystem::path& path);

struct FoundFiles {
  std::vector<std::filesystem::path> motions;  // supported motion files, sorted
  std::vector<std::filesystem::path>
      orphan_sidecars;  // NAME.json with no NAME.<motion ext> beside it
};

// Collects motion files from `inputs`: a folder is searched recursively (symbolic links to
// folders are not followed) for files with a supported extension (".bvh", any letter case); a
// file named directly is taken as a motion whatever its extension, except a ".json" file, which
// is checked as a sidecar. Every NAME.json met (in folders or named directly) for which no
// NAME.<supported ext> exists in the same folder is listed in orphan_sidecars. Both lists are
// sorted and free of duplicates. NotFound naming the input when an input does not exist;
// IOError when a folder cannot be read. Cost: one directory walk per folder input.
Result<FoundFiles> FindMotionFiles(const std::vector<std::filesystem::path>& inputs);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_MOTION_FILES_H_
