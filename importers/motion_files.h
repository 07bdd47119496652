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

#include "importers/isolated_parse.h"
#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Returns the whole content of the file. IOError naming the path and the operating system's
// reason (strerror of errno, e.g. "No such file or directory") when it cannot be opened or read,
// or when it is a folder. Cost: one read of the file.
Result<std::string> ReadFileBytes(const std::filesystem::path& path);

// The file formats this version tells apart. kAsf is a skeleton, not a motion: its motions are
// the .amc files that use it (kAsfAmc). kFbx, kGltf (JSON or .glb) and kCollada are read through
// assimp in a child process (assimp_reader.h, isolated_parse.h).
enum class MotionFormat { kUnknown, kBvh, kAsfAmc, kC3d, kTrc, kAsf, kFbx, kGltf, kCollada };

// "bvh", "asf/amc", "c3d", "trc", "asf" (a skeleton), "fbx", "gltf", "collada" or "unknown":
// what the CLI reports.
std::string_view MotionFormatName(MotionFormat format);

// Detects the format from the content first, then from the extension (any letter case:
// ".bvh", ".amc", ".c3d", ".trc", ".asf", ".fbx", ".gltf", ".glb", ".dae") as a fallback;
// kUnknown when neither says.
// Content, after an optional UTF-8 byte order mark and whitespace:
//  - BVH: first token "HIERARCHY" (any letter case);
//  - TRC: first line starting with "PathFileType";
//  - ASF: the first line that is not blank or a '#' comment is one of the ASF keywords
//    ":version", ":name", ":units", ":documentation", ":root", ":bonedata", ":hierarchy";
//  - AMC: that line is ":FULLY-SPECIFIED", ":DEGREES" or ":RADIANS" (any letter case), or it is
//    a frame number followed by a line starting with "root";
//  - C3D (binary): at least 512 bytes, byte 2 is 0x50, byte 1 points at a parameter block
//    inside the file whose processor byte is 84, 85 or 86;
//  - FBX, glTF, Collada: internal/scene_format.h (binary and text magics).
// Never fails; looks at no more than the first 4 KB (and one parameter-block byte).
MotionFormat DetectFormat(std::string_view bytes, const std::filesystem::path& path);

// Tunables of ParseMotion and ReadMotionFile (the CLI's import flags).
struct ParseOptions {
  // AMC frame rate in frames per second (AMC files do not store it). Default: CMU's 120.
  double amc_fps = 120.0;
  // The ASF skeleton for an AMC motion. Empty (the default): found beside the .amc, see
  // FindAsfForAmc.
  std::filesystem::path asf;
  // Sampling rate of FBX, glTF and Collada animations, frames per second; 0 (the default): the
  // file's (FBX time mode), else 30. See SceneParseOptions (assimp_reader.h).
  double scene_fps = 0;
  // Whether a scene file may name other files read from disk beside it (a .gltf's .bin); see
  // SceneParseOptions::external_files. Default true; the server's uploads set false.
  bool scene_external_files = true;
  // Which animation of a scene file holding several ParseMotion returns: its name, or its
  // 0-based index as text. Empty (the default): the file must hold exactly one.
  std::string animation{};
  // Limits of the helper process that parses FBX, glTF and Collada (isolated_parse.h).
  IsolationOptions isolation{};
};

// The ASF skeleton file for the AMC motion `amc`: options.asf when set (NotFound when it does
// not exist), else in the .amc's folder (extension ".asf" in any letter case), the first that
// exists of: <stem>.asf; <stem up to the first '_'>.asf (CMU: "02_01.amc" -> "02.asf"); the
// only .asf file of the folder. NotFound otherwise, naming the .amc and what was tried, e.g.
// "walk.amc: no ASF skeleton found (tried walk.asf; the folder holds 2 .asf files); name one
// with --asf". IOError when the folder cannot be read. Cost: one directory listing.
Result<std::filesystem::path> FindAsfForAmc(const std::filesystem::path& amc,
                                            const ParseOptions& options = {});

// Parses bytes of any supported format. The Motion's name is the file stem and its source the
// path; messages name the path. By DetectFormat:
//  - kBvh: ParseBvh (bvh_reader.h); kC3d: ParseC3d (c3d_reader.h); kTrc: ParseTrc
//    (trc_reader.h);
//  - kAsfAmc: the skeleton from FindAsfForAmc, read and parsed (errors name the .asf), then
//    ParseAmc at options.amc_fps (asf_amc_reader.h; positions in metres);
//  - kFbx, kGltf, kCollada: ParseScene (assimp_reader.h) in the helper process
//    mocapdb-scene-parse (ParseSceneIsolated, isolated_parse.h): its errors, and those of a crash,
//    a hang or a runaway allocation there. A file holding several animations gives the one
//    options.animation names (a file holding one gives it whatever options.animation says); without
//    that, InvalidArgument "<path>: holds 3 animations (Walk, Run, Idle); choose one with
//    --animation NAME" (ParseMotions gives them all); NotFound when options.animation names none of
//    them.
//  - kAsf: NotSupported ("an ASF skeleton, not a motion: import the .amc files that use it");
//  - kUnknown: NotSupported ("unrecognised motion format (supported: BVH, ASF/AMC, C3D, TRC, FBX,
//    glTF, Collada)").
Result<Motion> ParseMotion(std::string_view bytes, const std::filesystem::path& path,
                           const ParseOptions& options = {});

// Every motion of the file: the animations of an FBX, glTF or Collada scene, one per animation
// and in file order (named "<stem>#<animation>" when there are several); for the other formats
// ParseMotion's one motion. Errors as ParseMotion's (options.animation is not used).
Result<std::vector<Motion>> ParseMotions(std::string_view bytes, const std::filesystem::path& path,
                                         const ParseOptions& options = {});

// ReadFileBytes followed by ParseMotion.
Result<Motion> ReadMotionFile(const std::filesystem::path& path, const ParseOptions& options = {});

struct FoundFiles {
  std::vector<std::filesystem::path> motions;  // supported motion files, sorted
  std::vector<std::filesystem::path>
      orphan_sidecars;  // NAME.json with no NAME.<motion ext> beside it
};

// Collects motion files from `inputs`: a folder is searched recursively (symbolic links to
// folders are not followed) for files with a motion extension (".bvh", ".amc", ".c3d", ".trc",
// ".fbx", ".gltf", ".glb", ".dae", any letter case; ".asf" files are skeletons, not motions, and
// are not listed); a file named directly is taken as a motion whatever its extension, except a
// ".json" file, which is checked as a sidecar. Every NAME.json met (in folders or named directly)
// for which no NAME.<supported ext> exists in the same folder is listed in orphan_sidecars. Both
// lists are sorted and free of duplicates. NotFound naming the input when an input does not exist;
// IOError when a folder cannot be read. Cost: one directory walk per folder input.
Result<FoundFiles> FindMotionFiles(const std::vector<std::filesystem::path>& inputs);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_MOTION_FILES_H_
