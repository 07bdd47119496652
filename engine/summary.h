// File: engine/summary.h
//
// Summary vectors: one fixed-length vector per motion, whatever its length, so that a FLANN index
// (coarse_index.h) can prune an archive before the exact A-LTK / DTW / AMSS rerank (DESIGN.md,
// Search). Two kinds:
//   - kPiecewiseAggregate (PAA): the sequence is cut into `segments` equal-time segments and each
//     is averaged; a frame that straddles a segment border counts in both, weighted by the part
//     of it that falls inside (fractional PAA), so any length >= 1 works and a 1-frame sequence
//     repeats its frame. Keeps the coarse time order that the rerank measures care about.
//   - kStatistics: per-dimension mean, standard deviation, minimum, maximum and mean absolute
//     velocity; order-free, robust to timing differences.
// Rows are taken as equally spaced in time (the prepared pose sequence has every frame).
// Stateless; every function is pure and thread-safe.
//
// Usage:
//   SummaryOptions options;  // PAA, 8 segments
//   Eigen::VectorXf s = SummaryVector(prepared.poses, options);  // 8 * 66 values for 22 joints
#ifndef MOCAPDB_ENGINE_SUMMARY_H_
#define MOCAPDB_ENGINE_SUMMARY_H_

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>

#include "engine/feature_sequence.h"
#include "model/status.h"

namespace mocapdb::engine {

// Persistent: stored with an archive's index, never renumber.
enum class SummaryKind : int { kPiecewiseAggregate = 0, kStatistics = 1 };

// Upper bound of SummaryOptions::segments (a longer vector only slows the index down).
inline constexpr int kMaxSummarySegments = 1024;

struct SummaryOptions {
  // Which summary. Default PAA: keeps coarse time order.
  SummaryKind kind = SummaryKind::kPiecewiseAggregate;
  // PAA only: number of equal-time segments, 1..kMaxSummarySegments. The vector has
  // segments x dims values; cost O(frames x dims) regardless.
  int segments = 8;

  bool operator==(const SummaryOptions&) const = default;
};

// OK, or InvalidArgument "summary options: ..." for an unknown kind or segments outside
// 1..kMaxSummarySegments.
Status ValidateSummaryOptions(const SummaryOptions& options);

// Number of values SummaryVector returns for `dims`-dimensional rows: segments x dims for PAA,
// 5 x dims for statistics. REQUIRES: ValidateSummaryOptions(options).ok(), dims >= 0.
int SummaryLength(const SummaryOptions& options, int dims);

// The summary of `poses.features` (rows = time). Layout:
//   PAA: segment-major, [segment 0: dims values][segment 1: dims values]...; segment j averages
//     the time interval [j n / S, (j+1) n / S) of the n frames, frame i covering [i, i+1).
//   statistics: [mean][standard deviation (population, 1/n)][min][max][mean |v_{i+1} - v_i|],
//     each dims values; the velocity is per second when poses.frame_rate_hz > 0, else per frame,
//     and 0 for a 1-frame sequence.
// REQUIRES (programmer errors, checked): poses.length() >= 1, options valid. The result is finite
// when the input is. Cost O(frames x dims) time, one output allocation. Thread-safe.
Eigen::VectorXf SummaryVector(const FeatureSequence& poses, const SummaryOptions& options);

// A 64-bit hash of a summary's values (their bytes): the window index keeps it per motion to see
// that a motion stored again under the same id (other frames) needs its windows redone. O(count).
uint64_t SummaryHash(const float* values, size_t count);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_SUMMARY_H_
