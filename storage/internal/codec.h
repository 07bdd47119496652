// File: storage/internal/codec.h
//
// Private to storage/: the on-disk encodings of an archive's blobs and skeleton text.
// - Frame blobs: float32, little-endian, row after row (frames x values). float32 keeps the six
//   significant digits BVH files print and halves the size of doubles.
// - Skeletons: canonical JSON text (sorted keys, no spaces, offsets printed as the shortest text
//   that reads back to the same double), so that equal skeletons give equal bytes and the
//   archive can deduplicate them by ContentHash of that text. JSON keeps them readable from SQL
//   (json_extract) for the sql/ layer. Layout: {"joints":[{"channels":["Xposition",...],
//   "end_site":false,"name":"Hips","offset":[0.0,90.1,0.0],"parent":-1},...],"version":1}.
// Decoders validate everything and return Corruption naming `place`; nothing here throws.
// Stateless, thread-safe.
#ifndef MOCAPDB_STORAGE_INTERNAL_CODEC_H_
#define MOCAPDB_STORAGE_INTERNAL_CODEC_H_

#include <string>
#include <string_view>
#include <vector>

#include "model/motion.h"
#include "model/status.h"

namespace mocapdb::storage::internal {

// frames x (3 * joints) floats as little-endian float32 bytes. O(n).
std::string EncodePositions(const PoseMatrix& positions);
// Doubles narrowed to float32 (round to nearest), little-endian. O(n).
std::string EncodeChannels(const std::vector<double>& channels);

// A motion's two frame blobs as every backend stores them.
struct MotionBlobs {
  std::string positions;  // EncodePositions
  std::string channels;   // EncodeChannels
};
// What every backend's Put does before it takes the write lock: ValidateForPut (backend.h; its
// InvalidArgument), then the blobs. O(frames x values).
Result<MotionBlobs> ValidatedBlobs(const Motion& motion, std::string_view content_hash);

// Decodes a positions blob into rows x cols. Corruption "place: <what> blob has N bytes,
// expected M" when the size does not match.
Result<PoseMatrix> DecodePositions(std::string_view blob, int rows, int cols,
                                   std::string_view place);
// Decodes a channels blob of `count` float32 values into doubles. Corruption as above.
Result<std::vector<double>> DecodeChannels(std::string_view blob, size_t count,
                                           std::string_view place);

// The canonical JSON text of `skeleton` (see the file comment). REQUIRES: finite offsets.
std::string EncodeSkeleton(const Skeleton& skeleton);
// Parses EncodeSkeleton's text. Corruption naming `place` on malformed JSON, a missing or
// mistyped field, an unknown channel name or a parent that does not precede its child.
Result<Skeleton> DecodeSkeleton(std::string_view text, std::string_view place);

}  // namespace mocapdb::storage::internal

#endif  // MOCAPDB_STORAGE_INTERNAL_CODEC_H_
