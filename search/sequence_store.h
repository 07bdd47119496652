// File: search/sequence_store.h
//
// The stored sequences of a search session's configuration, decoded (engine/prepared_codec.h):
// by id through a cache bounded in bytes (least recently used dropped first), so that repeated
// queries do not decode the same rows again, whole or the features alone (all an A-LTK rerank
// needs: fewer bytes read, decoded and cached; search/README.md); in chunks without caching, for
// scans of the whole archive (building the window index, making AMSS sketches) that would only
// flush the cache; and samples of their rows, for the PCA fits of the window index and the AMSS
// sketch axes. It owns the session's Archive. Not thread-safe (one session, one thread); decoding
// runs on all cores.
#ifndef MOCAPDB_SEARCH_SEQUENCE_STORE_H_
#define MOCAPDB_SEARCH_SEQUENCE_STORE_H_

#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <unordered_map>
#include <utility>
#include <vector>

#include "engine/feature_sequence.h"
#include "engine/prepare.h"
#include "engine/prepared_codec.h"
#include "model/status.h"
#include "storage/archive.h"

namespace mocapdb::search {

class SequenceStore {
 public:
  using Decoded = std::vector<std::pair<int64_t, engine::Prepared>>;

  // `cache_bytes`: SessionOptions::cache_bytes (0 = keep nothing between calls of Get).
  SequenceStore(Archive archive, int64_t configuration_id, size_t cache_bytes);
  SequenceStore(const SequenceStore&) = delete;
  SequenceStore& operator=(const SequenceStore&) = delete;

  Archive& archive() { return archive_; }
  const Archive& archive() const { return archive_; }
  int64_t configuration_id() const { return configuration_id_; }

  // The decoded sequences of `ids`, in their order: cached ones, the others decoded now and
  // kept within the budget. With PreparedParts::kFeatures the poses may be empty (a cached whole
  // motion serves too; the others are read as a prefix of their blob, Archive::
  // LoadSequencePrefixes). Internal "<path>: motion 12 has no prepared row" for an id without
  // a row of the configuration; Corruption naming a damaged one.
  Result<std::vector<std::shared_ptr<const engine::Prepared>>> Get(
      const std::vector<int64_t>& ids, engine::PreparedParts parts = engine::PreparedParts::kAll);
  // The cached whole sequences of `id` (not the features alone), or null. Not a use (the cache
  // order does not change).
  const engine::Prepared* Cached(int64_t id) const;

  // The rows of `ids` decoded without caching (ids without a row left out), whole or the
  // features alone. Corruption naming a motion.
  Result<Decoded> Decode(const std::vector<int64_t>& ids,
                         engine::PreparedParts parts = engine::PreparedParts::kAll) const;
  // Decode in chunks of kChunk ids, each handed to `each`; stops at the first error.
  Status DecodeChunks(const std::vector<int64_t>& ids,
                      const std::function<Status(const Decoded&)>& each) const;
  // The same, one motion per call.
  Status DecodeEach(const std::vector<int64_t>& ids,
                    const std::function<Status(int64_t, const engine::Prepared&)>& each) const;
  // A sample for a PCA fit: the rows `rows_of` gives (`dims` columns) for kSampleMotions
  // motions spread evenly over `ids`, thinned evenly to at most kSampleRows rows.
  Result<engine::FeatureMatrix> SampleRows(
      const std::vector<int64_t>& ids, int dims,
      const std::function<engine::FeatureMatrix(const engine::Prepared&)>& rows_of) const;

  // Drops every cached sequence (after Reindex).
  void Clear();
  size_t cached_bytes() const { return cache_total_; }
  size_t cached_motions() const { return cache_.size(); }

  static constexpr size_t kChunk = 256;
  static constexpr size_t kSampleMotions = 64;
  static constexpr Eigen::Index kSampleRows = 32768;

 private:
  struct Entry {
    std::shared_ptr<const engine::Prepared> prepared;
    size_t bytes = 0;
    uint64_t last_use = 0;  // tick_ of the last Get that used it
    engine::PreparedParts parts = engine::PreparedParts::kAll;  // what `prepared` holds
  };
  Archive archive_;
  int64_t configuration_id_;
  size_t cache_bytes_;
  std::unordered_map<int64_t, Entry> cache_;
  size_t cache_total_ = 0;
  uint64_t tick_ = 0;
};

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_SEQUENCE_STORE_H_
