// File: importers/c3d_reader.h
//
// The C3D reader (binary marker data, c3d.org "The C3D File Format User Guide"): the 512-byte
// header block, the parameter section (groups and parameters of every type and dimension) and
// the 3-D point data, integer or floating point, in the three processor encodings the standard
// allows: 84 Intel (little-endian, IEEE float), 85 DEC (little-endian integers, VAX F-floating
// with its 16-bit words swapped and exponent bias 129), 86 MIPS/SGI (big-endian, IEEE float).
// There is no C3D library in Debian 12, so this is ours. Stateless and thread-safe.
//
// Markers become joints (no parents, no channels, end_site false, offsets 0): a marker set is a
// valid rig. Motion::channels stays empty. Positions stay in the file's unit (POINT:UNITS,
// usually "mm"), kept in labels["units"] because the motion model has no unit field. A point
// whose residual word is negative (the standard's "invalid" mark) is a gap: NaN x, y and z.
// Analog samples are skipped by their size (header word 3 values per frame).
//
// Which value wins (parameters first, the header when a parameter is missing or wrong):
//  - points per frame: POINT:USED, else header word 2;
//  - scale: POINT:SCALE when non-zero, else header words 7-8; negative means float data;
//  - frame rate: POINT:RATE when positive, else header words 11-12;
//  - data start block: POINT:DATA_START when it points past the parameter section and inside
//    the file, else header word 9 (sample13's Dance.c3d and golfswing.c3d store 0 there);
//  - frames: header words 4-5 (last - first + 1); when the first present of
//    TRIAL:ACTUAL_START_FIELD/END_FIELD (two 16-bit words each, low word first),
//    POINT:LONG_FRAMES and POINT:FRAMES (unsigned) says more, that count (more than 65,535
//    frames do not fit the header), unless the data is too short for it and long enough for
//    the header's count, which then wins.
// Parameter records are walked by their next-record offsets, and descriptions are not needed:
// mocap36.c3d (OptiTrack), whose POINT:LABELS lacks its description-length byte, parses with
// every label intact. Counts are read as unsigned 16-bit values (POINT:USED, FRAMES, DATA_START
// above 32,767 are stored as negative int16 by some writers).
//
// Robustness: every offset and count is checked against the file size before it is used; no
// allocation is sized by a header field that the file's size has not bounded.
#ifndef MOCAPDB_IMPORTERS_C3D_READER_H_
#define MOCAPDB_IMPORTERS_C3D_READER_H_

#include <string_view>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Parses the bytes of a C3D file. On success the Motion has name = stem of `source_name`,
// source = `source_name`, format "c3d", one joint per point named by POINT:LABELS (then
// LABELS2, LABELS3, ...), trimmed, with duplicates made unique by "_2", "_3", ... and empty or
// missing labels named "marker_N" (N 1-based); frame_rate_hz, frame_count, positions (frames x
// 3 * points, scaled to the file's unit, NaN gaps), channels empty, labels {"units": POINT:UNITS}
// when the file has that parameter.
//
// Errors name the place "<source_name>: byte <offset>":
//  - Corruption: a file shorter than its header (an empty file: byte 0), a parameter block or
//    data start outside the file, a parameter record running past the end of the file, point
//    data shorter than the frames need ("frame 12 of 450 needs bytes 40960..41216, the file
//    has 40000"), a processor type other than 84/85/86, no frame rate anywhere;
//  - InvalidArgument: a second header byte other than 0x50 (not a C3D file), last frame before
//    first frame;
//  - NotSupported: no 3-D points: "only rotations (ROTATION:USED = 19)" when the file's data is
//    the ROTATION group's, else "an analog-only file is not a motion".
// Cost: O(bytes) time; memory O(frames * points) plus the parameters.
Result<Motion> ParseC3d(std::string_view bytes, std::string_view source_name);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_C3D_READER_H_
