// File: importers/positions_csv.h
//
// Exports world joint positions as CSV, for spreadsheets, plotting and other tools.
// Stateless and thread-safe.
#ifndef MOCAPDB_IMPORTERS_POSITIONS_CSV_H_
#define MOCAPDB_IMPORTERS_POSITIONS_CSV_H_

#include <string>

#include "model/motion.h"

namespace mocapdb {

// CSV of world positions of frames [first, last] (0-based, inclusive): the header
// "frame,time_s,<joint>_x,<joint>_y,<joint>_z,..." (every joint, End Sites included, in joint
// order; a name holding ',', '"' or a line break is quoted as RFC 4180 says), then one row per
// frame: the frame's index in `motion` (not in the range), its time frame / frame_rate_hz in
// seconds (0 when the rate is not positive), then the coordinates in the motion's units.
// Numbers are the shortest text that reads back to the same float; a NaN coordinate (a gap) is
// an empty field. LF line ends, a line end after the last row.
// REQUIRES (checked, programmer error): 0 <= first <= last < frame_count and positions of
// frame_count x (3 * joint_count). Cost: O((last - first + 1) * joint_count).
std::string WritePositionsCsv(const Motion& motion, int first, int last);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_POSITIONS_CSV_H_
