// File: search/query.h
//
// What a query asks for (QueryOptions) and what it returns (SearchResult): the value types of
// the search session's query path (search_session.h), shared by its candidate sources
// (candidate_source.h) and the exact rerank (rerank.h). Plain structs; no behaviour.
#ifndef MOCAPDB_SEARCH_QUERY_H_
#define MOCAPDB_SEARCH_QUERY_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "engine/amss_subsequence.h"
#include "engine/partial.h"
#include "engine/score.h"
#include "model/motion.h"

namespace mocapdb::search {

// The coarse filter of partial AMSS queries (QueryOptions::partial_amss_filter).
enum class PartialAmssFilter {
  kSubsequenceEstimate,  // engine/amss_subsequence.h over every passing motion (the default)
  kWindowIndex,          // the window index of A-LTK and DTW (kept for comparison: low recall)
};

struct QueryOptions {
  engine::Measure measure = engine::Measure::kAltk;
  int k = 10;            // results, >= 1
  std::string where;     // SQL filter as for `list --where`; blank = every motion
  bool partial = false;  // best segment of each motion (motions shorter than the query skip)
  engine::PartialOptions partial_options;  // mode (default subsequence) and slide
  int candidates = 0;      // motions the candidate source passes on; 0 = its default count; >= 0
  bool exact = false;      // skip the coarse filter: rerank every motion passing the filter
  bool want_path = false;  // alignment paths in the hits
  int threads = 0;         // 0 = all cores
  // Asked between batches of the rerank (on the calling thread only): true stops the query with
  // Cancelled "query: cancelled". Null = never. The PostgreSQL extension's cancel and
  // statement_timeout arrive here.
  std::function<bool()> cancelled;
  // Partial AMSS queries on large filter results only: which candidate source names the
  // candidates (search_session.h, SourceFor) and the estimate's Dinkelbach passes.
  PartialAmssFilter partial_amss_filter = PartialAmssFilter::kSubsequenceEstimate;
  engine::AmssSubsequenceOptions partial_amss;
};

struct SearchHit {
  int64_t motion_id = 0;
  std::string name;
  Labels labels;
  engine::MatchScore score;  // start_frame / end_frame set for partial matches
};

struct QueryTiming {
  double prepare_ms = 0;  // preparing the query clip
  double filter_ms = 0;   // the SQL metadata filter
  double coarse_ms = 0;   // the candidate source (coarse index, window index or estimate)
  double rerank_ms = 0;   // loading candidates' sequences and exact scoring
  double total_ms = 0;
};

struct SearchResult {
  std::vector<SearchHit> hits;  // best first (score descending, ties by id), at most k
  int passed_filter = 0;        // motions passing --where (the query motion excluded)
  int candidates = 0;     // motions reranked: scored exactly, or proven out of the top k by a bound
  int skipped_short = 0;  // partial: motions shorter than the query
  // Motions not compared because their joint layout (values per pose row: another rig, another
  // joint count) differs from the query's. Counted among those passing the filter when one is
  // given, else among all.
  int other_layouts = 0;
  // How the query was compared: "canonical" (on the canonical joints, across rigs), "rig-only"
  // (its own rig's joints), with ", no root trajectory" for rigs without a hip or shoulder pair
  // (search/configuration.h PreparationFor).
  std::string comparison;
  // Which: "coarse index" (the summaries' FLANN index), "window index" (partial A-LTK / DTW),
  // "banded AMSS estimate" (whole-motion AMSS) or "subsequence AMSS estimate" (partial AMSS);
  // empty when every passing motion was scored.
  std::string coarse_filter;
  // A coarse filter chose the candidates (coarse_filter names it).
  bool coarse_used() const { return !coarse_filter.empty(); }
  int query_frames = 0;  // frames of the prepared query
  QueryTiming timing;
};

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_QUERY_H_
