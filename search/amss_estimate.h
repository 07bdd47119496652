// File: search/amss_estimate.h
//
// The AMSS candidate sources. The pose summary predicts A-LTK and DTW but not AMSS (search/
// README.md), so AMSS queries estimate AMSS itself on every passing motion of the query's
// layout and rerank the best exactly:
//   BandedAmssEstimate      "banded AMSS estimate" (whole motions, engine/amss_band.h): unit
//                           frame differences projected on 8 principal axes, the AMSS DP in a
//                           band of 0.1 x the longer length;
//   SubsequenceAmssEstimate "subsequence AMSS estimate" (partial queries,
//                           engine/amss_subsequence.h): PartialMatch's criterion on the same
//                           sketches, a few Dinkelbach passes; motions with fewer sketch rows
//                           than the query are left out (shorter_left_out).
// Both read one AmssSketches: the axes per layout, fitted on the layout's first AMSS query to a
// sample of its motions, and each motion's sketch once a query needed it, kept within
// SessionOptions::amss_sketch_bytes (beyond it a query's missing sketches are made for it and
// dropped). Nothing is stored in the archive: the axes follow its content, so a new session
// refits them. Not thread-safe; the estimates run on all cores.
#ifndef MOCAPDB_SEARCH_AMSS_ESTIMATE_H_
#define MOCAPDB_SEARCH_AMSS_ESTIMATE_H_

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <unordered_map>
#include <vector>

#include "engine/amss_band.h"
#include "engine/amss_subsequence.h"
#include "search/candidate_source.h"
#include "search/sequence_store.h"

namespace mocapdb::search {

class AmssSketches {
 public:
  // Reads rows from `store` (which must outlive it); keeps at most `budget_bytes` of sketches.
  AmssSketches(SequenceStore* store, size_t budget_bytes);

  // The request.want passed motions with the best estimate for the query, best first, ties by
  // id; with `partial` the subsequence estimate (shorter motions counted in shorter_left_out),
  // else the banded one. Makes the layout's axes and the pool's missing sketches first.
  // When want >= the passed motions, all of them (all_passed). Corruption naming a motion.
  Result<Candidates> Best(const CandidateRequest& request,
                          const engine::AmssSubsequenceOptions* partial);

  size_t sketches() const { return sketches_.size(); }
  size_t bytes() const { return bytes_; }

 private:
  SequenceStore* store_;
  size_t budget_bytes_;
  std::map<int, engine::FeatureMatrix> axes_;  // by values per pose row
  std::unordered_map<int64_t, std::shared_ptr<const engine::AmssSketchMatrix>> sketches_;
  size_t bytes_ = 0;
};

class BandedAmssEstimate final : public CandidateSource {
 public:
  explicit BandedAmssEstimate(AmssSketches* sketches) : sketches_(sketches) {}
  std::string_view name() const override { return "banded AMSS estimate"; }
  int DefaultCount(int k, size_t layout_motions) const override {
    return DefaultAmssCandidates(k, layout_motions);
  }
  Result<Candidates> Choose(const CandidateRequest& request) override {
    return sketches_->Best(request, nullptr);
  }

 private:
  AmssSketches* sketches_;
};

class SubsequenceAmssEstimate final : public CandidateSource {
 public:
  explicit SubsequenceAmssEstimate(AmssSketches* sketches) : sketches_(sketches) {}
  std::string_view name() const override { return "subsequence AMSS estimate"; }
  int DefaultCount(int k, size_t layout_motions) const override {
    return DefaultPartialAmssCandidates(k, layout_motions);
  }
  // The estimate's passes: QueryOptions::partial_amss.
  Result<Candidates> Choose(const CandidateRequest& request) override {
    return sketches_->Best(request, &request.options->partial_amss);
  }

 private:
  AmssSketches* sketches_;
};

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_AMSS_ESTIMATE_H_
