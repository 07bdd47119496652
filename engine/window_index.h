// File: engine/window_index.h
//
// The coarse filter of partial queries (issue 4): a short query must not need a full scan of
// every long motion. A whole-motion summary (summary.h) says nothing about where a 1-second piece
// sits in a long motion, so this index summarises windows of every motion instead, at several
// lengths, and finds the motions holding windows close to pieces of the query. The exact partial
// rerank (partial.h) then runs on those motions only.
//
// Windows: rows [start, start + W) of a motion's pose sequence (poses of every frame), for
// W = min_window * 2^s, s = 0 .. scales - 1, starting every W / 2 rows, plus one window ending at
// the last row. A window's vector: each pose row projected on the first `components` principal
// axes of the archive's pose rows (pca.h, fitted once on a sample when the index is created),
// then averaged over `segments` equal parts of the window (PAA); segments x components values.
// Each scale is its own CoarseIndex (FLANN kd-trees) keyed by motion id x 2^20 + window ordinal.
//
// A query of L >= min_window rows uses the largest scale W <= L (the top scale for longer ones).
// Its pieces of W rows start every W / 8 rows (so one piece starts within W / 16 of any motion
// window's start; at most kMaxQueryPieces pieces, the spacing widened to fit), and each piece asks
// its scale for its nearest windows. A motion's distance is the smallest over its windows and the
// pieces; the k nearest motions are returned, widening the window search until k distinct motions
// pass the filter or every window was seen.
//
// Persistent state: Serialize stores the options, the PCA model, each motion's id, row count and
// content hash (the caller's hash of the motion's prepared data: a motion stored again with other
// frames under the same id is detected) in one checksummed part, and each scale's CoarseIndex
// bytes in a part of its own, loaded on demand: a query needs one scale.
//
// Thread safety: const methods may run concurrently; Add and Remove must be serialised with every
// other call.
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(WindowIndex index, WindowIndex::Create(sample_rows, {}));
//   MOCAPDB_RETURN_IF_ERROR(index.Add(id, hash, prepared.poses));
//   auto motions = index.NearestMotions(query.poses, 100, [](int64_t) { return true; });
#ifndef MOCAPDB_ENGINE_WINDOW_INDEX_H_
#define MOCAPDB_ENGINE_WINDOW_INDEX_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "engine/coarse_index.h"
#include "engine/feature_sequence.h"
#include "model/status.h"

namespace mocapdb::engine {

// Ordinals per motion in a window id (id = motion id * kWindowsPerMotion + ordinal).
inline constexpr int64_t kWindowsPerMotion = int64_t{1} << 20;
// Pieces of a query searched at most (the spacing widens beyond).
inline constexpr int kMaxQueryPieces = 32;

struct WindowIndexOptions {
  // Shortest window in pose rows, >= segments and a multiple of it. A query shorter than this
  // cannot use the index (the caller scans). 16 rows = 0.53 s at 30 Hz.
  int min_window = 16;
  // Window lengths min_window x 2^s for s < scales, 1..12. Default 16 .. 512 rows.
  int scales = 6;
  // PAA parts per window, 1..min_window.
  int segments = 4;
  // Principal components kept per pose row, >= 1 (at most the pose dimension).
  int components = 8;
  // Search parameters of each scale's kd-trees (not stored: given again to Deserialize). Default
  // one tree: about the recall of four with a smaller stored part per scale (measured with the
  // default components: engine/README.md, Decisions).
  CoarseIndexOptions index = OneTree();

  static CoarseIndexOptions OneTree() {
    CoarseIndexOptions o;
    o.trees = 1;
    return o;
  }
};

// OK, or InvalidArgument "window index options: ..." naming the field out of range.
Status ValidateWindowIndexOptions(const WindowIndexOptions& options);

class WindowIndex {
 public:
  // An empty index over pose rows of sample_rows.cols() values, its PCA fitted to the sample's
  // rows (n x d; n >= 1, finite). components is capped at min(n, d). InvalidArgument for invalid
  // options, an empty or non-finite sample.
  static Result<WindowIndex> Create(const Eigen::Ref<const Eigen::MatrixXf>& sample_rows,
                                    const WindowIndexOptions& options);

  // Create, then the windows of every motion `for_each` hands to its sink (it calls the sink
  // once per motion and returns the first error, its own or the sink's), each scale's kd-trees
  // built once over all of them: faster than Add per motion for a whole archive. The sink's
  // errors are Add's.
  using MotionSink =
      std::function<Status(int64_t motion_id, uint64_t content_hash, const FeatureSequence& poses)>;
  static Result<WindowIndex> Build(const Eigen::Ref<const Eigen::MatrixXf>& sample_rows,
                                   const WindowIndexOptions& options,
                                   const std::function<Status(const MotionSink&)>& for_each);

  WindowIndex(WindowIndex&& other) noexcept;
  WindowIndex& operator=(WindowIndex&& other) noexcept;
  WindowIndex(const WindowIndex&) = delete;
  WindowIndex& operator=(const WindowIndex&) = delete;
  ~WindowIndex();

  // Add and Remove REQUIRE every scale loaded (else InvalidArgument "window index: scale 2 is
  // not loaded"); NearestMotions the query's scale.
  // Adds the windows of `poses` (rows = time) under `motion_id` with the caller's content hash.
  // A motion shorter than min_window adds no window (still listed: Contains is true).
  // InvalidArgument when the id is present, is < 0 or >= 2^43, the row width is not pose_dims(),
  // a value is not finite, or the motion has more windows than kWindowsPerMotion at the smallest
  // scale (over 8 million rows by default); the index is unchanged then. O(rows x (d c + scales))
  // plus the kd-tree insertions.
  Status Add(int64_t motion_id, uint64_t content_hash, const FeatureSequence& poses);

  // Removes every window of `motion_id`. NotFound when absent.
  Status Remove(int64_t motion_id);

  bool Contains(int64_t motion_id) const;
  // The content hash given to Add, and the motion's row count. REQUIRES Contains(motion_id).
  uint64_t ContentHash(int64_t motion_id) const;
  int Rows(int64_t motion_id) const;
  // Listed motions, ascending.
  std::vector<int64_t> MotionIds() const;
  int motions() const;
  int64_t windows() const;  // over every scale
  int pose_dims() const;
  const WindowIndexOptions& options() const;

  // Order-independent hash of the (motion id, content hash) pairs: equal to FingerprintOf the
  // same pairs. O(1).
  uint64_t Fingerprint() const;
  static uint64_t FingerprintOf(const std::vector<int64_t>& ids,
                                const std::vector<uint64_t>& content_hashes);

  // The window length a query of `rows` rows searches: the largest scale <= rows (the top one for
  // longer queries), or 0 when rows < min_window (no scale fits: scan instead).
  int ScaleFor(int rows) const;

  // The k motions nearest `query` (rows = time, pose_dims() wide) among those with keep(id) and
  // at least as many rows as the query, as (motion id, distance), nearest first, ties by id.
  // Fewer than k only when fewer such motions exist. Empty when ScaleFor(query.length()) is 0 or
  // k <= 0. InvalidArgument for a query of another width or a non-finite value, or when its
  // scale is not loaded.
  Result<std::vector<std::pair<int64_t, float>>> NearestMotions(
      const FeatureSequence& query, int k, const std::function<bool(int64_t)>& keep) const;

  // Bytes for storage in parts (format in window_index.cc): [0] the header (options, PCA, motion
  // table), [1 + s] the windows of scale s (CoarseIndex::Serialize bytes), so that a reader loads
  // only the scale a query searches. REQUIRES every scale loaded (checked). O(size).
  std::vector<std::string> Serialize() const;
  // The inverse of Serialize's part 0, searching with `search` (trees, checks); no scale is loaded
  // yet (LoadScale). Corruption "window index: ..." for a wrong magic or version, a checksum or
  // length mismatch, or inconsistent content. Never crashes on any input.
  static Result<WindowIndex> Deserialize(std::string_view header, const CoarseIndexOptions& search);
  // Scales (window lengths) the index has; whether scale s is in memory.
  int scales() const;
  bool ScaleLoaded(int scale) const;
  // Loads scale `scale` from Serialize's part 1 + scale. Corruption "window index: scale 2: ..."
  // when the bytes are damaged or do not hold exactly the windows of the listed motions.
  Status LoadScale(int scale, std::string_view bytes);
  // The scale a query of `rows` rows searches (the one of ScaleFor), or -1 when none fits.
  int ScaleOf(int rows) const;

 private:
  struct State;
  explicit WindowIndex(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

// The scale a query of `rows` rows searches with these options: the largest s with
// min_window x 2^s <= rows (s < scales), or -1 when rows < min_window.
int WindowScaleOf(const WindowIndexOptions& options, int rows);
// Windows a motion of `rows` rows has at window length `window` (0 when rows < window).
int64_t WindowCount(int rows, int window);
// Row where window `ordinal` of that motion starts.
int WindowStart(int rows, int window, int64_t ordinal);

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_WINDOW_INDEX_H_
