// File: search/window_source.h
//
// The window index as a candidate source: partial A-LTK and DTW queries ("window index"). A
// summary of a whole motion says nothing about where a short piece sits in a long one, so
// partial queries take their candidates from engine/window_index.h (windows of 16..512 rows of
// every motion of the main layout, a FLANN index per window scale) and the exact partial
// alignment runs over those whole motions. The index is made on the first partial query that
// needs it (or by Ensure, which `reindex` calls): loaded from the archive when stored and
// current (only the query's scale is read), brought up to date with Add / Remove when motions
// changed, built from the stored sequences (streamed in chunks) otherwise, and saved in parts
// when the session is writable. Not thread-safe.
#ifndef MOCAPDB_SEARCH_WINDOW_SOURCE_H_
#define MOCAPDB_SEARCH_WINDOW_SOURCE_H_

#include <cstdint>
#include <memory>
#include <string>

#include "engine/window_index.h"
#include "search/candidate_source.h"
#include "search/sequence_store.h"
#include "search/summary_index.h"

namespace mocapdb::search {

class WindowIndexSource final : public CandidateSource {
 public:
  // Over the main layout of `summaries`, reading rows from `store`; both must outlive it.
  WindowIndexSource(SequenceStore* store, const SummaryIndex* summaries,
                    const engine::WindowIndexOptions& options, bool writable);

  std::string_view name() const override { return "window index"; }
  int DefaultCount(int k, size_t layout_motions) const override {
    return DefaultPartialCandidates(k, layout_motions);
  }
  // Ensures the query's window scale, then the request.want motions whose windows are nearest
  // the query among the passed ones; passed motions shorter than the query are counted in
  // shorter_left_out. REQUIRES the main layout and a query of at least options.min_window rows.
  Result<Candidates> Choose(const CandidateRequest& request) override;

  // Makes the index current (every scale loaded). Errors: Corruption for a damaged prepared
  // row; storage errors on save.
  Status Ensure() { return Ensure(-1); }
  // The index, or null before Ensure (or when no motion is stored).
  const engine::WindowIndex* index() const { return windows_.get(); }
  IndexSource source() const { return source_; }
  // Why the index was updated or built ("no stored window index", "fingerprint differs: 3
  // added, 0 removed, 1 changed"); empty when loaded as stored.
  const std::string& note() const { return note_; }
  int min_window() const { return options_.min_window; }

 private:
  // Ensure with only scale `scale` (-1: all) loaded when the stored index is current.
  Status Ensure(int scale);
  // Builds the index from every main-layout motion's stored sequences, streamed in chunks.
  Status Build();
  // Loads scale `scale` (-1: every scale) from the archive. Corruption when a part is missing,
  // damaged or of another save than the header.
  Status LoadScales(int scale);

  SequenceStore* store_;
  const SummaryIndex* summaries_;
  engine::WindowIndexOptions options_;
  bool writable_;
  std::unique_ptr<engine::WindowIndex> windows_;
  IndexSource source_ = IndexSource::kRebuilt;
  std::string note_;
  uint64_t stored_fingerprint_ = 0;  // of the stored parts windows_ was loaded from
};

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_WINDOW_SOURCE_H_
