// Regression tests from fuzz/prepared_codec_fuzz inputs (issue 7): each input that made
// engine::DecodePrepared crash, hang or misbehave, checked byte for byte against the fixed
// behaviour. The seeds live in fuzz/corpus/prepared_codec/regression_*.bin as well.
#include <gtest/gtest.h>

#include <cstdint>
#include <cstring>
#include <string>

#include "engine/prepared_codec.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;

void PutU32(std::string* out, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) out->push_back(static_cast<char>((v >> (8 * i)) & 0xff));
}

void PutF64(std::string* out, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, sizeof(bits));
  for (int i = 0; i < 8; ++i) out->push_back(static_cast<char>((bits >> (8 * i)) & 0xff));
}

// A sequence header (rows, cols, source_frames, rate) with no body.
void PutEmptySequence(std::string* out, std::uint32_t cols) {
  PutU32(out, 0);
  PutU32(out, cols);
  PutU32(out, 0);
  PutF64(out, 30.0);
}

// fuzz/corpus/prepared_codec/regression_empty_wide.bin: 52 bytes, two sequences of 0 rows and
// 2^31 - 1 columns. The finiteness check walked every column of the empty matrix: 47 s in the
// sanitizer build before the fix. It is a valid (empty) encoding, and must decode at once.
TEST(PreparedCodecFuzzTest, EmptySequenceWithHugeColumnCountDecodesAtOnce) {
  std::string blob = "MCPR";
  PutU32(&blob, 1);  // version 1 (poses first), the layout of the fuzzer's inputs
  PutU32(&blob, 0);  // no joints
  PutEmptySequence(&blob, 2147483647u);
  PutEmptySequence(&blob, 2147483647u);
  ASSERT_EQ(blob.size(), 52u);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Prepared prepared, DecodePrepared(blob));
  EXPECT_EQ(prepared.poses.length(), 0);
  EXPECT_EQ(prepared.poses.dims(), 2147483647);
  EXPECT_EQ(prepared.features.length(), 0);
  EXPECT_EQ(EncodePrepared(prepared, 1), blob);  // the one encoding of this value
}

TEST(PreparedCodecFuzzTest, ColumnCountBeyondInt32IsRefused) {
  std::string blob = "MCPR";
  PutU32(&blob, 1);  // version 1 (poses first), the layout of the fuzzer's inputs
  PutU32(&blob, 0);
  PutEmptySequence(&blob, 2147483648u);
  PutEmptySequence(&blob, 3);
  EXPECT_THAT(DecodePrepared(blob).status(),
              StatusIs(StatusCode::kCorruption, "poses: 0 x 2147483648 is too large"));
}

// fuzz/corpus/prepared_codec/regression_source_frames_min.bin (the fuzzer's crash input, 97
// bytes): a features sequence whose source_frames is INT32_MIN. The error message computed
// source_frames - 1, a signed overflow (UBSan). Now refused before the frames are read.
TEST(PreparedCodecFuzzTest, MostNegativeSourceFrameCountIsRefused) {
  std::string blob = "MCPR";
  PutU32(&blob, 1);  // version 1 (poses first), the layout of the fuzzer's inputs
  PutU32(&blob, 1);  // joint 0
  PutU32(&blob, 0);
  PutU32(&blob, 1);  // poses: 1 x 3 of 1 source frame
  PutU32(&blob, 3);
  PutU32(&blob, 1);
  PutF64(&blob, 30.0);
  PutU32(&blob, 0);
  for (int i = 0; i < 3; ++i) PutU32(&blob, 0x3f800000u);  // 1.0f
  PutU32(&blob, 1);  // features: 1 x 3, source_frames INT32_MIN
  PutU32(&blob, 3);
  PutU32(&blob, 0x80000000u);
  PutF64(&blob, 30.0);
  PutU32(&blob, 0);
  for (int i = 0; i < 3; ++i) PutU32(&blob, 0x3f800000u);
  EXPECT_THAT(DecodePrepared(blob).status(),
              StatusIs(StatusCode::kCorruption,
                       "prepared blob: features: source frame count -2147483648 is negative"));
}

}  // namespace
}  // namespace mocapdb::engine
