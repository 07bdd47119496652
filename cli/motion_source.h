// File: cli/motion_source.h
//
// Where a command's clip comes from: a motion file on disk, or a stored motion (id or name) when
// an archive is given and no such file exists; optionally cut to --frames A:B.
#ifndef MOCAPDB_CLI_MOTION_SOURCE_H_
#define MOCAPDB_CLI_MOTION_SOURCE_H_

#include <string>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::cli {

struct Clip {
  Motion motion;
  int first_frame = 0;  // frame of the stored or file motion that is frame 0 of `motion`
};

// NotFound "CLIP: no such file" (mentioning --db when no archive is given) or the archive's
// NotFound; the importer's errors as they are; InvalidArgument for a bad frame range.
Result<Clip> LoadClip(const std::string& clip, const std::string& archive_path,
                      const std::string& frames);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_MOTION_SOURCE_H_
