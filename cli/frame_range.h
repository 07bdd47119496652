// File: cli/frame_range.h
//
// The --frames A:B syntax: 0-based, inclusive; "A:" runs to the last frame, ":B" starts at 0, ""
// is every frame, "N" is the single frame N.
#ifndef MOCAPDB_CLI_FRAME_RANGE_H_
#define MOCAPDB_CLI_FRAME_RANGE_H_

#include <string_view>
#include <utility>

#include "model/status.h"

namespace mocapdb::cli {

// (first, last) within [0, frame_count). InvalidArgument naming the spec when it is malformed,
// empty (B < A) or outside the motion.
Result<std::pair<int, int>> ParseFrameRange(std::string_view spec, int frame_count);

}  // namespace mocapdb::cli

#endif  // MOCAPDB_CLI_FRAME_RANGE_H_
