// File: engine/prepared_codec.h
//
// A compact binary form of a Prepared motion for SQLite blobs. Little-endian throughout:
//
//   offset  size  field
//   0       4     magic "MCPR"
//   4       4     u32 format version (2; 1 is still read)
//   8       4     u32 joint count J
//   12      4J    i32 joint indices
//   then two sequences, each:
//           4     u32 rows R
//           4     u32 columns C
//           4     i32 source_frames
//           8     f64 frame_rate_hz
//           4R    i32 frames
//           4RC   f32 features, row-major
//   version 2: the keypoint features first, then the poses; version 1: poses first.
//
// Features first so that an A-LTK query, which needs only the features (the keypoint rows, fewer
// than the frames), can read a prefix of the blob (PreparedPrefixBytes) and decode it alone
// (PreparedParts::kFeatures); SQLite then leaves the poses' overflow pages unread.
//
// Norms are not stored: decoding recomputes them (ComputeNorms), so a round trip of a sequence
// whose norms were computed that way is exact. Decode validates every size and the sequence
// invariants (frames strictly increasing in [0, source_frames), finite values). The blob holds
// no checksum: storage hashes its blobs. Stateless, thread-safe.
#ifndef MOCAPDB_ENGINE_PREPARED_CODEC_H_
#define MOCAPDB_ENGINE_PREPARED_CODEC_H_

#include <cstdint>
#include <string>
#include <string_view>

#include "engine/prepare.h"
#include "model/status.h"

namespace mocapdb::engine {

// The format version EncodePrepared writes. Persistent.
inline constexpr std::uint32_t kPreparedCodecVersion = 2;

// What to decode: everything, or the joints and the keypoint features only (the poses left
// empty: what an A-LTK rerank needs).
enum class PreparedParts { kAll, kFeatures };

// The parts holding SequenceFor(prepared, measure): the features alone for kAltk, all else.
inline PreparedParts PartsFor(Measure measure) {
  return measure == Measure::kAltk ? PreparedParts::kFeatures : PreparedParts::kAll;
}

// The bytes of `prepared` as in the file comment: 12 + 4J + 2 * 20 + 4R(1 + C) per sequence, in
// the layout of `version` (1 or 2; 1 for tests and archives written before). REQUIRES sizes
// that fit 32 bits (asserted). Cost: O(size). Thread-safe.
std::string EncodePrepared(const Prepared& prepared, std::uint32_t version = kPreparedCodecVersion);

// The inverse of EncodePrepared (either version). Corruption "prepared blob: ..." saying what is
// wrong: a short or long blob ("truncated: needs 5312 bytes, has 4000"), a wrong magic, an
// unsupported version, joint indices not ascending, fewer pose columns than 3J (more are the
// extension columns), frames not strictly increasing or outside [0, source_frames), a frame rate
// <= 0, a NaN/inf feature. With kFeatures only the header, the joints and the features are read
// and checked; `bytes` may then be a prefix of the blob (PreparedPrefixBytes) and the poses are
// empty. Cost: O(bytes read). Thread-safe.
Result<Prepared> DecodePrepared(std::string_view bytes, PreparedParts parts = PreparedParts::kAll);

// The bytes a blob's first kPreparedHeadBytes (or all of it, when shorter) must show to place
// its sections.
inline constexpr size_t kPreparedHeadBytes = 4096;

// How many leading bytes of a blob of `size` bytes DecodePrepared(..., parts) reads, from `head`
// (its first min(size, kPreparedHeadBytes) bytes): the end of the features for kFeatures of a
// version 2 blob, else `size` (version 1 keeps the features last; an unreadable header is left
// to DecodePrepared to name). Never more than `size`. Cost: O(1). Thread-safe.
size_t PreparedPrefixBytes(std::string_view head, size_t size, PreparedParts parts);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PREPARED_CODEC_H_
