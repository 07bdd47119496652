// File: importers/bvh_reader.h
//
// The BVH (Biovision Hierarchy) reader: HIERARCHY with one ROOT, JOINTs and End Sites, OFFSET,
// CHANNELS (0 to 6 distinct channels in any order), then MOTION with "Frames:", "Frame Time:"
// and one line of values per frame. Tabs, CRLF, blank lines, a UTF-8 byte order mark, leading
// '+' and exponents are accepted. World positions are computed by forward kinematics (see
// forward_kinematics.h: position channels replace the OFFSET, rotations apply in file order).
//
// Speed: a hand-written tokenizer over the byte span and std::from_chars for numbers, no
// allocation per value; the frame buffer is reserved from the "Frames:" count, capped by what
// the remaining bytes could possibly hold. Stateless and thread-safe.
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(std::string bytes, ReadFileBytes(path));
//   MOCAPDB_ASSIGN_OR_RETURN(Motion motion, ParseBvh(bytes, "walk.bvh"));
#ifndef MOCAPDB_IMPORTERS_BVH_READER_H_
#define MOCAPDB_IMPORTERS_BVH_READER_H_

#include <string_view>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb {

// Parses BVH text. On success the Motion has name = stem of `source_name`, source =
// `source_name`, format "bvh", the skeleton (End Sites as joints "<parent>_End", made unique
// with a suffix "_2", "_3", ... when the name is taken; end_site = true, no channels),
// frame_rate_hz = 1 / Frame Time (snapped to the nearest integer when within 1e-4 relative,
// since files print e.g. 0.0333333 for 30 Hz), frame_count, channels (raw values, degrees) and
// positions (world, by forward kinematics). labels stay empty.
//
// Errors name the place as "<source_name>:<1-based line>" and say what was expected and found:
//  - InvalidArgument: a truncated file ("expected 195 frames, found 120"), a frame line with the
//    wrong number of values ("frame 5 has 131 values, expected 132"; frames count from 0), an
//    unknown channel ("unknown channel 'Xrotaton'"), a CHANNELS count that does not match the
//    names or exceeds 6, a repeated channel, unbalanced braces, NaN/inf/out-of-range or
//    malformed numbers, "Frames:" < 1, a missing or non-positive Frame Time, a duplicate joint
//    name, data after the last frame.
//  - NotSupported: several ROOTs; a hierarchy with no channels at all.
// Cost: one pass over the text, O(bytes + frames * channels); memory O(frames * channels).
Result<Motion> ParseBvh(std::string_view text, std::string_view source_name);

// Tunables of ParseBvh.
struct BvhParseOptions {
  // Compute `positions` by forward kinematics (default true). false leaves positions empty
  // (0 x 0) and skips the FK cost, for callers that only need the skeleton and channels.
  bool compute_positions = true;
};

// ParseBvh with options; ParseBvh(text, source_name) equals ParseBvh(text, source_name, {}).
Result<Motion> ParseBvh(std::string_view text, std::string_view source_name,
                        const BvhParseOptions& options);

}  // namespace mocapdb

#endif  // MOCAPDB_IMPORTERS_BVH_READER_H_
