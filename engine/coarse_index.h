// File: engine/coarse_index.h
//
// The coarse filter of the search pipeline (DESIGN.md, Search): a FLANN forest of randomised
// kd-trees (flann::KDTreeIndex, Muja & Lowe, "Scalable Nearest Neighbor Algorithms for High
// Dimensional Data", TPAMI 2014) over one summary vector per motion (summary.h), keyed by motion
// id. A query takes its nearest candidates from here and reranks them exactly; pruning is only as
// good as its recall, so bench/engine/coarse_index_bench.cc reports recall against brute force.
//
// Decisions:
// - FLANN stays behind coarse_index.cc (house rule 2); this header exposes only Eigen and Status.
// - Distances are Euclidean (FLANN's L2 is squared; converted). Ties are ordered by id.
// - Points are copied in; FLANN only points at them (TOOLCHAIN.md), the index owns the storage.
// - Growth: Add inserts into the existing trees; once the stored points exceed rebuild_factor x
//   the count at the last build, the forest is rebuilt (O(n log n)). Remove marks a point dead;
//   once dead points outnumber live ones the forest is rebuilt without them.
// - Serialize stores the points and (by default) the trees themselves, so a loaded index answers
//   exactly as the saved one did: FLANN 1.9.2 shuffles with std::random_device while building
//   (kdtree_index.h, buildIndexImpl), so two builds of the same points give different trees and,
//   with a finite `checks`, possibly different approximate answers. `seed` still fixes the
//   std::rand part of the build. Deserialize checks a checksum and FLANN's header against the
//   stored points before FLANN sees a byte, since FLANN terminates the process on a mismatched
//   load (TOOLCHAIN.md).
//
// Thread safety: Knn, KnnFiltered, size, dims, Fingerprint and Serialize are const and may run
// concurrently with each other; Add and Remove must be serialised with every other call.
//
// Usage:
//   MOCAPDB_ASSIGN_OR_RETURN(CoarseIndex index, CoarseIndex::Build(ids, summaries, {}));
//   for (auto [id, distance] : index.Knn(query_summary, 50)) Rerank(id);
//   std::string blob = index.Serialize();  // stored by the search layer as an SQLite blob
#ifndef MOCAPDB_ENGINE_COARSE_INDEX_H_
#define MOCAPDB_ENGINE_COARSE_INDEX_H_

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "model/status.h"

namespace mocapdb::engine {

// Sentinel for CoarseIndexOptions::checks: exact search (FLANN_CHECKS_UNLIMITED).
inline constexpr int kExactChecks = -1;

struct CoarseIndexOptions {
  // Behaviour.
  // Rebuild once the stored points exceed this factor x the count at the last build; > 1 and
  // <= 1000. Lower: better trees after growth, more rebuilds (each O(n log n)).
  double rebuild_factor = 2;
  // Serialize the trees with the points (default): Deserialize then loads instead of rebuilding
  // and answers exactly as the saved index did. false: points only (smaller), the forest is
  // rebuilt on load.
  bool serialize_trees = true;

  // Performance (measured in bench/engine/coarse_index_bench.cc; engine/README.md, Decisions).
  // Randomised kd-trees, 1..64. More trees: higher recall per check, build time and memory x trees.
  // With checks == kExactChecks one tree is built whatever this says (FLANN's exact search reads
  // only the first).
  int trees = 4;
  // Leaves examined per query, >= 1, or kExactChecks for an exact answer (a full kd-tree search).
  // Recall and query time both grow with it; the default's measured recall and speed against
  // brute force: engine/README.md, Decisions. Keep it >= 10 k.
  int checks = 512;
  // Seeds std::rand, which FLANN's tree building uses (see the file comment for what it cannot
  // fix).
  unsigned seed = 1;
};

// OK, or InvalidArgument "coarse index options: ..." naming the field out of range.
Status ValidateCoarseIndexOptions(const CoarseIndexOptions& options);

// Motion id -> summary vector, searchable by Euclidean k-nearest neighbours. Move-only; a
// moved-from index may only be assigned to or destroyed.
class CoarseIndex {
 public:
  // Indexes row i of `points` (n x d) under ids[i]. An empty index (n = 0) is valid: Knn returns
  // nothing; when d = 0 as well, the first Add sets the dimension.
  // InvalidArgument "coarse index: ..." for ids.size() != n, d = 0 with n > 0, a non-finite
  // value (naming the id), a duplicate id (naming it) or invalid options; Internal if FLANN
  // fails (out of memory). Cost O(n d) copy + FLANN build O(trees n log n d).
  static Result<CoarseIndex> Build(std::vector<int64_t> ids, Eigen::MatrixXf points,
                                   const CoarseIndexOptions& options);

  CoarseIndex(CoarseIndex&& other) noexcept;
  CoarseIndex& operator=(CoarseIndex&& other) noexcept;
  CoarseIndex(const CoarseIndex&) = delete;
  CoarseIndex& operator=(const CoarseIndex&) = delete;
  ~CoarseIndex();

  // Adds `point` under `id`. InvalidArgument when `id` is present, when point.size() != dims()
  // (the "mixed lengths" case) or a value is not finite; the index is unchanged then. Internal if
  // FLANN fails (the index must then be rebuilt with Build). Amortised O(trees log n d); a rebuild
  // when the growth threshold is crossed. Not thread-safe.
  Status Add(int64_t id, const Eigen::Ref<const Eigen::VectorXf>& point);

  // Removes `id` so that no search returns it. NotFound "coarse index: id N not present" when
  // absent. O(1), plus a rebuild when dead points come to outnumber live ones. Not thread-safe.
  Status Remove(int64_t id);

  // The min(k, size()) nearest live points to `query`, as (id, Euclidean distance), nearest
  // first, ties by id. Approximate unless options.checks == kExactChecks. Empty when k <= 0, the
  // index is empty or `query` has a non-finite value. REQUIRES query.size() == dims() (checked)
  // on a non-empty index. Cost about O(checks d + k log k). Thread-safe against other const calls.
  std::vector<std::pair<int64_t, float>> Knn(const Eigen::Ref<const Eigen::VectorXf>& query,
                                             int k) const;

  // Like Knn, restricted to ids with keep(id) true: asks FLANN for more neighbours (x4 each
  // round) until k of them pass or every live point was seen; once the widened k reaches 1/8 of
  // the index it scans all live points exactly instead (calling keep once per point). Returns
  // fewer than k only when fewer than k live ids pass. `keep` may be called many times per id.
  std::vector<std::pair<int64_t, float>> KnnFiltered(
      const Eigen::Ref<const Eigen::VectorXf>& query, int k,
      const std::function<bool(int64_t)>& keep) const;

  // Live points. O(1).
  int size() const;
  // Vector length; 0 only for an index built empty with no dimension and never added to. O(1).
  int dims() const;
  // True when `id` is live. O(1).
  bool Contains(int64_t id) const;

  // Content fingerprint of the live (id, point) set, independent of insertion order and of the
  // trees: equals FingerprintOf of the same pairs in any order. Any added, removed or changed
  // point changes it (a 64-bit hash, so with probability 2^-64 it does not). O(1), kept current
  // by Add and Remove.
  uint64_t Fingerprint() const;
  // The fingerprint of these pairs (row i of `points` under ids[i]), without building an index.
  // REQUIRES ids.size() == points.rows() (checked). O(n d).
  static uint64_t FingerprintOf(const std::vector<int64_t>& ids, const Eigen::MatrixXf& points);

  // Bytes for storage (format in coarse_index.cc): a versioned header, ids, points, the FLANN
  // trees when options.serialize_trees, and a checksum. Size about n (8 + 4 d) bytes plus the
  // trees. O(n d) (plus FLANN's LZ4 compression of the trees).
  std::string Serialize() const;

  // The inverse of Serialize, with `options` for searching and future rebuilds (stored trees are
  // used only when their count is the one `options` would build; else the forest is rebuilt).
  // Corruption "coarse index: ..." for a wrong magic, an unsupported version, a length or
  // checksum mismatch, inconsistent content (duplicate id, non-finite value, FLANN header that
  // does not match the points); InvalidArgument for invalid options. Never crashes and never
  // reaches FLANN with bytes that fail the checksum. O(bytes), or a build when rebuilding.
  static Result<CoarseIndex> Deserialize(std::string_view bytes, const CoarseIndexOptions& options);

 private:
  struct State;
  explicit CoarseIndex(std::unique_ptr<State> state);
  std::unique_ptr<State> state_;
};

}  // namespace mocapdb::engine

#endif  // MOCAPDB_ENGINE_COARSE_INDEX_H_
