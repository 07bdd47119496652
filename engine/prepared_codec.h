// File: engine/prepared_codec.h
//
// A compact binary form of a Prepared motion for SQLite blobs. Little-endian throughout:
//
//   offset  size  field
//   0       4     magic "MCPR"
//   4       4     u32 format version (1)
//   8       4     u32 joint count J
//   12      4J    i32 joint indices
//   then two sequences, poses first, then features, each:
//           4     u32 rows R
//           4     u32 columns C
//           4     i32 source_frames
//           8     f64 frame_rate_hz
//           4R    i32 frames
//           4RC   f32 features, row-major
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
inline constexpr std::uint32_t kPreparedCodecVersion = 1;

// The bytes of `prepared` as in the file comment: 12 + 4J + 2 * 20 + 4R(1 + C) per sequence.
// REQUIRES sizes that fit 32 bits (asserted). Cost: O(size). Thread-safe.
std::string EncodePrepared(const Prepared& prepared);

// The inverse of EncodePrepared. Corruption "prepared blob: ..." saying what is wrong: a short or
// long blob ("truncated: needs 5312 bytes, has 4000"), a wrong magic, an unsupported version,
// joint indices not ascending, fewer pose columns than 3J (more are the extension columns), frames
// not strictly increasing or outside [0, source_frames), a frame rate <= 0, a NaN/inf feature.
// Cost: O(size). Thread-safe.
Result<Prepared> DecodePrepared(std::string_view bytes);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_PREPARED_CODEC_H_
