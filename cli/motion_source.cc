// Loading a command's clip: see motion_source.h.
#include "cli/motion_source.h"

#include <filesystem>

#include "cli/frame_range.h"
#include "importers/motion_files.h"
#include "storage/archive.h"

namespace mocapdb::cli {

Result<Clip> LoadClip(const std::string& clip, const std::string& archive_path,
                      const std::string& frames) {
  Motion motion;
  std::error_code ec;
  if (std::filesystem::is_regular_file(clip, ec)) {
    MOCAPDB_ASSIGN_OR_RETURN(motion, ReadMotionFile(clip));
  } else if (!archive_path.empty()) {
    OpenOptions options;
    options.read_only = true;
    MOCAPDB_ASSIGN_OR_RETURN(Archive archive, Archive::Open(archive_path, options));
    MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, archive.Resolve(clip));
    MOCAPDB_ASSIGN_OR_RETURN(motion, archive.Load(info.id));
  } else {
    return Status::NotFound(clip, "no such file (give --db DB to name a stored motion)");
  }
  Clip out;
  if (frames.empty()) {
    out.motion = std::move(motion);
    return out;
  }
  MOCAPDB_ASSIGN_OR_RETURN(auto range, ParseFrameRange(frames, motion.frame_count));
  MOCAPDB_ASSIGN_OR_RETURN(out.motion, SliceFrames(motion, range.first, range.second));
  out.first_frame = range.first;
  return out;
}

}  // namespace mocapdb::cli
