// File: importers/bvh_writer.h
//
// Writes a Motion back as BVH text (export of whole motions or of a frame range). Numbers are
// printed in the shortest form that reads back to the same double (std::to_chars), so parsing
// the output gives the same channels bit for bit and the same positions to float precision.
// Stateless and thread-safe.
#ifndef MOCAPDB_IMPORTERS_BVH_WRITER_H_
#define MOCAPDB_IMPORTERS_BVH_WRITER_H_

#include <string>

#include "model/motion.h"

namespace mocapdb {

// BVH text of frames [first, last] (0-based, inclusive) of `motion`: the hierarchy (joints in
// depth-first order, End Sites as "End Site"; their generated names are not written and come back
// as "<parent>_End"), "Frames:", "Frame Time:" (1 / frame_rate_hz) and one line per frame, tab
// indented, LF line ends. Joints that are not in depth-first order in the skeleton are written in
// depth-first order with their channels reordered to match.
// REQUIRES (checked, programmer error): 0 <= first <= last < frame_count, frame_rate_hz > 0,
// exactly one root (joint 0), channels.size() == frame_count * channel_count. Callers with user
// input validate the range first (SliceFrames does).
// Cost: O((last - first + 1) * channel_count) time, output about 10 bytes per value.
std::string WriteBvh(const Motion& motion, int first, int last);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_BVH_WRITER_H_
