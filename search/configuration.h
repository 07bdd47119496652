// File: search/configuration.h
//
// A search configuration: how every stored motion is prepared (engine::PrepareOptions) and
// summarised for the coarse index (engine::SummaryOptions). Its canonical text is the key of the
// archive's `configurations` table, so the rows derived with it (prepared sequences, summaries,
// the index) are never mixed with those of another configuration. The coarse index's own
// parameters (trees, checks) are NOT part of it: they change no stored row, only how the index
// is searched, so they are session options (search_session.h).
//
// Key layout (one line; persistent, only ever extended with a new version):
//   "search=1|prepare:<engine::PrepareOptionsKey>|summary:kind=paa,segments=5"
//   (kind "paa" with segments, or "statistics"). The summary part is found from the end, so a
//   joint name containing '|' inside the prepare part cannot confuse the parser.
//
// The default summary (DefaultSearchConfig) was chosen by the coarse filter's recall on the
// Bandai Namco archive (bench/search/query_bench.cc; search/README.md).
// Stateless; every function is thread-safe.
#ifndef MOCAPDB_SEARCH_CONFIGURATION_H_
#define MOCAPDB_SEARCH_CONFIGURATION_H_

#include <Eigen/Core>
#include <string>
#include <string_view>

#include "engine/prepare.h"
#include "engine/summary.h"
#include "model/motion.h"
#include "model/status.h"
#include "storage/archive.h"

namespace mocapdb::search {

struct SearchConfig {
  engine::PrepareOptions prepare;  // default: engine::PrepareOptions{}
  engine::SummaryOptions summary;  // default: see DefaultSearchConfig
  bool operator==(const SearchConfig&) const = default;
};

// What a new archive gets: PrepareOptions{} and the measured summary design (PAA over 5
// equal-time segments of the normalised poses: 330 values for 22 joints).
SearchConfig DefaultSearchConfig();

// The canonical key text (see the file comment). Equal configs give equal text.
std::string ConfigurationKey(const SearchConfig& config);
// The inverse: ParseConfigurationKey(ConfigurationKey(c)) == c. InvalidArgument
// "configuration key: ..." for an unknown version, a missing part, or a bad prepare or summary
// part (the engine's message included).
Result<SearchConfig> ParseConfigurationKey(std::string_view key);

// "paa:5" or "statistics" (for tables).
std::string SummaryName(const engine::SummaryOptions& summary);

// The archive's current configuration, parsed. On an archive without one (new, or made before
// schema v3) the default is made current first when the archive is writable; a read-only archive
// without one gets NotFound "<path>: no current configuration: open it writable once (e.g. run
// `mocapdb reindex <path>`)". Corruption when the stored key does not parse.
struct CurrentConfig {
  Configuration stored;
  SearchConfig config;
};
Result<CurrentConfig> EnsureCurrentConfiguration(Archive* archive, bool writable);

// Makes `config` the archive's current configuration (reusing its id when it was used before).
// Rows of other configurations become stale: kept, never used. NotSupported when read-only.
Result<CurrentConfig> SetConfiguration(Archive* archive, const SearchConfig& config);

// The preparation a motion of `skeleton` gets under `options`, and what it is compared as:
// a rig that does not map to the canonical joints is prepared on its own joints ("rig-only"
// instead of "canonical"), and a rig without a left/right hip or shoulder pair (a marker set)
// without the root trajectory ("..., no root trajectory"), and a rig without rotation channels
// among PrepareOptions::rotation_joints (marker data), or any rig compared as canonical, without
// the joint rotations (", no joint rotations" for the former). Such motions get another joint
// layout and are searched among their own kind (search_session.h). Pure; thread-safe.
struct MotionPreparation {
  engine::PrepareOptions options;
  std::string comparison;  // "canonical", "rig-only", "rig-only, no root trajectory", ...
};
MotionPreparation PreparationFor(const Skeleton& skeleton, const engine::PrepareOptions& options);

// A motion's stored row for `configuration_id`: engine::Prepare with PreparationFor's options,
// the encoded sequences and the summary of the poses. Prepare's errors (InvalidArgument naming the
// motion). Cost: Prepare plus O(frames x dims). Thread-safe.
struct PreparedForStorage {
  engine::Prepared prepared;
  StoredPreparation row;
};
Result<PreparedForStorage> PrepareForStorage(const Motion& motion, const SearchConfig& config,
                                             int64_t configuration_id);

}  // namespace mocapdb::search

#endif  // MOCAPDB_SEARCH_CONFIGURATION_H_
