// One pair's score, path and local matrix: see pair_comparison.h.
#include "cli/pair_comparison.h"

#include "engine/prepare.h"

namespace mocapdb::cli {

Result<PairComparison> ComparePair(search::SearchSession& session, const engine::Prepared& query,
                                   int first_frame, int64_t match, engine::Measure measure,
                                   const engine::PartialOptions* partial, int max_cells) {
  PairComparison out;
  MOCAPDB_ASSIGN_OR_RETURN(out.score,
                           session.Compare(query, match, measure, partial, /*want_path=*/true));
  MOCAPDB_ASSIGN_OR_RETURN(std::shared_ptr<const engine::Prepared> motion,
                           session.StoredSequences(match));
  const engine::FeatureSequence& a = engine::SequenceFor(query, measure);
  const engine::FeatureSequence& b = engine::SequenceFor(*motion, measure);
  out.matrix = engine::ComputeLocalMatrix(measure, a, b, max_cells);
  for (auto& [i, j] : out.score.path) i += first_frame;
  for (int& f : out.matrix.row_frames) f += first_frame;
  out.first_frame = first_frame;
  out.query_frames = a.source_frames;
  out.match_frames = b.source_frames;
  return out;
}

}  // namespace mocapdb::cli
