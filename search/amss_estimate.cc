// The AMSS candidate sources: see amss_estimate.h.
#include "search/amss_estimate.h"

#include <algorithm>
#include <utility>

#include "engine/parallel.h"

namespace mocapdb::search {

AmssSketches::AmssSketches(SequenceStore* store, size_t budget_bytes)
    : store_(store), budget_bytes_(budget_bytes) {}

Result<Candidates> AmssSketches::Best(const CandidateRequest& request,
                                      const engine::AmssSubsequenceOptions* partial) {
  Candidates out;
  const std::vector<int64_t>& pool = *request.passed;
  if (static_cast<size_t>(request.want) >= pool.size()) {
    out.ids = pool;  // the estimate could only cost time
    out.all_passed = true;
    return out;
  }
  const engine::Prepared& query = *request.query;
  const int dims = query.poses.dims();
  auto axes = axes_.find(dims);
  if (axes == axes_.end()) {
    MOCAPDB_ASSIGN_OR_RETURN(
        const engine::FeatureMatrix rows,
        store_->SampleRows(request.layout->ids, dims, [](const engine::Prepared& p) {
          return engine::FrameDifferences(p.poses);
        }));
    axes = axes_.emplace(dims, engine::AmssSketchAxes(rows, engine::kAmssSketchDims)).first;
  }
  // Sketches the pool lacks: from cached sequences, the rest decoded in chunks without caching
  // them (a scan of the archive would only flush the sequence cache). They are kept for the next
  // queries while SessionOptions::amss_sketch_bytes allows, else only for this one (`made_now`).
  std::vector<int64_t> from_cache, from_rows;
  for (int64_t id : pool) {
    if (sketches_.count(id) > 0) continue;
    (store_->Cached(id) != nullptr ? from_cache : from_rows).push_back(id);
  }
  std::unordered_map<int64_t, std::shared_ptr<const engine::AmssSketchMatrix>> made_now;
  const auto add_sketches = [&](const std::vector<int64_t>& ids,
                                const std::vector<const engine::FeatureSequence*>& poses) {
    std::vector<std::shared_ptr<const engine::AmssSketchMatrix>> made(ids.size());
    engine::ParallelFor(ids.size(), request.options->threads, [&](size_t i) {
      made[i] = std::make_shared<const engine::AmssSketchMatrix>(
          engine::AmssSketch(*poses[i], axes->second));
    });
    for (size_t i = 0; i < ids.size(); ++i) {
      const size_t bytes = static_cast<size_t>(made[i]->size()) * sizeof(float);
      if (bytes_ + bytes <= budget_bytes_) {
        bytes_ += bytes;
        sketches_[ids[i]] = std::move(made[i]);
      } else {
        made_now[ids[i]] = std::move(made[i]);
      }
    }
  };
  {
    std::vector<const engine::FeatureSequence*> poses;
    for (int64_t id : from_cache) poses.push_back(&store_->Cached(id)->poses);
    add_sketches(from_cache, poses);
  }
  MOCAPDB_RETURN_IF_ERROR(
      store_->DecodeChunks(from_rows, [&](const SequenceStore::Decoded& decoded) {
        std::vector<int64_t> ids;
        std::vector<const engine::FeatureSequence*> poses;
        for (const auto& [id, p] : decoded) {
          ids.push_back(id);
          poses.push_back(&p.poses);
        }
        add_sketches(ids, poses);
        return Status::Ok();
      }));

  const engine::AmssSketchMatrix q = engine::AmssSketch(query.poses, axes->second);
  std::vector<const engine::AmssSketchMatrix*> sketches;
  std::vector<int64_t> ids;
  for (int64_t id : pool) {
    auto it = sketches_.find(id);
    if (it == sketches_.end()) {
      it = made_now.find(id);
      if (it == made_now.end()) continue;  // no stored row: Sequences reports it later
    }
    if (partial != nullptr && it->second->rows() < q.rows()) {
      ++out.shorter_left_out;  // shorter than the query: the scan would skip it
      continue;
    }
    sketches.push_back(it->second.get());
    ids.push_back(id);
  }
  std::vector<double> estimate(ids.size());
  const engine::AmssBandOptions band;
  engine::ParallelFor(ids.size(), request.options->threads, [&](size_t i) {
    estimate[i] = partial != nullptr ? engine::AmssSubsequenceEstimate(q, *sketches[i], *partial)
                                     : engine::AmssBandEstimate(q, *sketches[i], band);
  });
  std::vector<size_t> order(ids.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  const size_t keep = std::min(order.size(), static_cast<size_t>(std::max(request.want, 0)));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(),
                    [&](size_t a, size_t b) {
                      return estimate[a] != estimate[b] ? estimate[a] > estimate[b]
                                                        : ids[a] < ids[b];
                    });
  out.ids.reserve(keep);
  for (size_t i = 0; i < keep; ++i) out.ids.push_back(ids[order[i]]);
  return out;
}

}  // namespace mocapdb::search
