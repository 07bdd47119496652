// File: search/summary_index.h
//
// The summaries' coarse index: the candidate source of whole-motion A-LTK and DTW queries
// ("coarse index"). It owns the stored summary vectors of the configuration split by joint
// layout (values per pose row; motions of different layouts are never compared) and a FLANN
// index over each layout's summaries (engine/coarse_index.h). The main layout (the most
// motions) has its index persisted per configuration with the fingerprint of the summaries it
// holds; on Open it is
//   loaded   when the stored fingerprint equals CoarseIndex::FingerprintOf the stored summaries,
//   updated  by Add / Remove when motions were imported or removed since (CoarseIndex rebuilds
//            itself once grown by rebuild_factor), or
//   rebuilt  when there is none, it is corrupt (its blob's checksum fails) or cannot be updated,
// and saved when the session is writable. The other layouts' indexes are built in memory (they
// are usually few). CoarseIndex::Deserialize checks the blob before FLANN sees a byte.
// Not thread-safe.
#ifndef MOCAPDB_SEARCH_SUMMARY_INDEX_H_
#define MOCAPDB_SEARCH_SUMMARY_INDEX_H_

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "engine/coarse_index.h"
#include "engine/summary.h"
#include "search/candidate_source.h"
#include "storage/archive.h"

namespace mocapdb::search {

// How the index got into memory on Open (or after Reindex).
enum class IndexSource { kLoaded, kUpdated, kRebuilt };
const char* IndexSourceName(IndexSource source);  // "loaded", "updated", "rebuilt"

class SummaryIndex final : public CandidateSource {
 public:
  // Reads every stored summary of `configuration_id`, splits them by layout and gets each
  // layout's index as the file comment says (saving the main one when `writable`). Errors:
  // Corruption from a damaged summary row; storage errors; InvalidArgument for bad `options`.
  // A corrupt stored index is not an error (it is rebuilt; note() says why).
  static Result<std::unique_ptr<SummaryIndex>> Open(Archive* archive, int64_t configuration_id,
                                                    const engine::SummaryOptions& summary,
                                                    const engine::CoarseIndexOptions& options,
                                                    bool writable);

  std::string_view name() const override { return "coarse index"; }
  int DefaultCount(int k, size_t layout_motions) const override {
    return DefaultCandidates(k, layout_motions);
  }
  // The request.want nearest summaries of the query's layout among the passed motions
  // (CoarseIndex::KnnFiltered widens until enough pass).
  Result<Candidates> Choose(const CandidateRequest& request) override;

  // The main layout (empty when nothing is stored), and the layout of `pose_dims` values per
  // pose row (null when no stored motion has it).
  const Layout& main() const { return main_; }
  const Layout* Find(int pose_dims) const;
  bool has_other_layouts() const { return !others_.empty(); }
  // Motions with a stored row (all layouts), and motions of the archive without one.
  int64_t stored() const { return stored_; }
  int64_t missing() const { return missing_; }
  // The SummaryHash of each main-layout motion, parallel to main().ids (the window index's
  // content hashes), and the one of `id` (null when not in the main layout).
  const std::vector<uint64_t>& main_hashes() const { return main_hashes_; }
  const uint64_t* HashOf(int64_t id) const;

  const engine::CoarseIndex& index() const { return *index_; }
  IndexSource source() const { return source_; }
  // Why the index was updated or rebuilt ("no stored index", "stored index is corrupt: ...",
  // "fingerprint differs: 2 added, 1 removed"); empty when loaded as stored.
  const std::string& note() const { return note_; }

 private:
  SummaryIndex() = default;
  Status LoadMain(Archive* archive, const Eigen::MatrixXf& points, int length);

  engine::SummaryOptions summary_;
  engine::CoarseIndexOptions options_;
  int64_t configuration_id_ = 0;
  Layout main_;
  std::vector<uint64_t> main_hashes_;
  std::unique_ptr<engine::CoarseIndex> index_;
  struct Other {
    Layout layout;
    std::unique_ptr<engine::CoarseIndex> index;
  };
  std::map<int, Other> others_;  // by pose dims
  IndexSource source_ = IndexSource::kRebuilt;
  std::string note_;
  int64_t stored_ = 0;
  int64_t missing_ = 0;
};

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_SUMMARY_INDEX_H_
