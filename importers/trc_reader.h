// File: importers/trc_reader.h
//
// The TRC reader (Motion Analysis "track row column" marker text, also written by Vicon, Cortex,
// OpenSim and Filmbox): a "PathFileType" line, a line of header keys (DataRate, CameraRate,
// NumFrames, NumMarkers, Units, OrigDataRate, OrigDataStartFrame, OrigNumFrames, ...) and a
// line of their values, the marker names line ("Frame#", "Time", then one name per marker, each
// spanning its X/Y/Z columns), the coordinate names line (X1 Y1 Z1 ...), then one row per frame:
// frame number, time, three coordinates per marker. Fields are tab-separated (CR LF or LF).
//
// Markers become joints (no parents, no channels, offsets 0, end_site false), so a marker set is
// a valid rig; Motion::channels stays empty. Positions stay in the file's unit (Units: "mm",
// "cm", "m", ...), which is kept in labels["units"] because the motion model has no unit field.
// An empty coordinate field is a missing marker: that marker's x, y and z are NaN (a gap) in
// that frame. Stateless and thread-safe.
//
// Decisions (checked on ../shared/data/samples/c3d/TRCSamples):
//  - The marker count is the larger of the names on the names line and the widest frame row;
//    NumMarkers is not trusted: Gait.trc declares 66, names 33 and has rows with 105 markers
//    (unlabelled trajectories). Markers without a name are "marker_N" (N 1-based); duplicate
//    names get "_2", "_3", ...; names are trimmed.
//  - A frame row with fewer fields than the marker count is padded with gaps (writers drop
//    trailing empty fields). A marker with any of its three fields empty is a gap.
//  - A file with fewer frame rows than NumFrames is an error, not a silent recovery
//    (Truncated.trc ends inside its header and is an error naming the line).
#ifndef MOCAPDB_IMPORTERS_TRC_READER_H_
#define MOCAPDB_IMPORTERS_TRC_READER_H_

#include <string_view>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Parses TRC text. On success the Motion has name = stem of `source_name`, source =
// `source_name`, format "trc", one joint per marker (see the file comment), frame_rate_hz =
// DataRate (CameraRate when DataRate is absent), frame_count = the number of frame rows (equal
// to NumFrames when that is given), positions in the file's unit with NaN gaps, channels empty,
// labels {"units": the Units value} when the file states one.
//
// Errors are InvalidArgument with the place "<source_name>:<line>" (1-based) and, for a field,
// "column <c>" (1-based, tab-separated) in the fault:
//  - a first line that is not "PathFileType", a missing header key or value line, keys and
//    values of different counts, a missing or non-positive DataRate/CameraRate, a NumFrames or
//    NumMarkers that is not a non-negative integer;
//  - a missing names line (its first field must be "Frame#");
//  - a malformed number in a frame row ("column 7: malformed number 'abc'"), NaN or infinite;
//  - fewer frame rows than NumFrames ("expected 487 frames, found 120"), or more;
//  - no frames at all.
//  - more than 100,000 markers declared or found, or a pose matrix of more than 8 values per
//    byte of text plus 10^6 (hostile input: one very wide row and many short ones).
// Memory is bounded by the text: no allocation is sized by a header count.
// Cost: two passes over the text, O(bytes + frames * markers).
Result<Motion> ParseTrc(std::string_view text, std::string_view source_name);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_TRC_READER_H_
