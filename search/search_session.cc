// The search pipeline over an archive: see search_session.h.
#include "search/search_session.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <unordered_set>
#include <utility>

#include "engine/batch.h"
#include "engine/parallel.h"
#include "engine/prepared_codec.h"
#include "engine/summary.h"

namespace mocapdb::search {
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

// Values per pose dimension in a summary vector.
int SummaryBlocks(const engine::SummaryOptions& summary) {
  return engine::SummaryLength(summary, 1);
}

}  // namespace

const char* IndexSourceName(IndexSource source) {
  switch (source) {
    case IndexSource::kLoaded:
      return "loaded";
    case IndexSource::kUpdated:
      return "updated";
    case IndexSource::kRebuilt:
      return "rebuilt";
  }
  return "?";
}

SearchSession::SearchSession(Archive archive, SessionOptions options, CurrentConfig current)
    : archive_(std::move(archive)), options_(std::move(options)), current_(std::move(current)) {}
SearchSession::SearchSession(SearchSession&&) noexcept = default;
SearchSession& SearchSession::operator=(SearchSession&&) noexcept = default;
SearchSession::~SearchSession() = default;

Result<SearchSession> SearchSession::Open(Archive archive, const SessionOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(engine::ValidateCoarseIndexOptions(options.index));
  MOCAPDB_ASSIGN_OR_RETURN(CurrentConfig current,
                           EnsureCurrentConfiguration(&archive, options.writable));
  SearchSession session(std::move(archive), options, std::move(current));
  MOCAPDB_RETURN_IF_ERROR(session.LoadIndex());
  return session;
}

Status SearchSession::LoadIndex() {
  const int64_t config_id = current_.stored.id;
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<StoredPreparation> rows,
                           archive_.LoadPreparations(config_id, nullptr, false));
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int64_t> missing,
                           archive_.MissingPreparations(config_id));
  missing_ = static_cast<int64_t>(missing.size());
  motion_count_ = static_cast<int64_t>(rows.size()) + missing_;

  // Motions of one layout (summary length, i.e. values per pose row) are comparable; the
  // largest layout is the main one, whose index is persisted. The others get in-memory indexes.
  std::map<int, std::vector<size_t>> by_length;
  for (size_t i = 0; i < rows.size(); ++i) {
    by_length[static_cast<int>(rows[i].summary.size())].push_back(i);
  }
  int length = 0;
  size_t main_size = 0;
  for (const auto& [len, members] : by_length) {
    if (members.size() > main_size) length = len, main_size = members.size();
  }
  const int blocks = SummaryBlocks(current_.config.summary);
  other_layouts_.clear();
  for (const auto& [len, members] : by_length) {
    if (len == length) continue;
    Layout layout;
    Eigen::MatrixXf layout_points(static_cast<Eigen::Index>(members.size()), len);
    for (size_t k = 0; k < members.size(); ++k) {
      layout.ids.push_back(rows[members[k]].motion_id);
      layout_points.row(static_cast<Eigen::Index>(k)) =
          Eigen::Map<const Eigen::RowVectorXf>(rows[members[k]].summary.data(), len);
    }
    MOCAPDB_ASSIGN_OR_RETURN(engine::CoarseIndex built,
                             engine::CoarseIndex::Build(layout.ids, layout_points, options_.index));
    layout.index = std::make_shared<engine::CoarseIndex>(std::move(built));
    other_layouts_[blocks > 0 ? len / blocks : 0] = std::move(layout);
  }
  Eigen::MatrixXf points(static_cast<Eigen::Index>(main_size), length);
  ids_.clear();
  ids_.reserve(main_size);
  summary_hashes_.clear();
  summary_hashes_.reserve(main_size);
  windows_.reset();
  window_note_.clear();
  amss_axes_.clear();
  amss_sketches_.clear();
  amss_sketch_bytes_ = 0;
  for (size_t i : by_length.empty() ? std::vector<size_t>{} : by_length[length]) {
    points.row(static_cast<Eigen::Index>(ids_.size())) =
        Eigen::Map<const Eigen::RowVectorXf>(rows[i].summary.data(), length);
    ids_.push_back(rows[i].motion_id);
    summary_hashes_.push_back(engine::SummaryHash(rows[i].summary.data(), rows[i].summary.size()));
  }
  pose_dims_ = blocks > 0 ? length / blocks : 0;
  const uint64_t fingerprint = engine::CoarseIndex::FingerprintOf(ids_, points);

  Result<StoredIndex> stored = archive_.LoadIndex(config_id);
  index_.reset();
  index_note_.clear();
  if (!stored.ok() && !stored.status().IsNotFound()) return stored.status();
  if (stored.ok()) {
    Result<engine::CoarseIndex> loaded =
        engine::CoarseIndex::Deserialize(stored->data, options_.index);
    if (!loaded.ok()) {
      index_note_ = "stored index is corrupt: " + std::string(loaded.status().message());
    } else if (stored->fingerprint == fingerprint && loaded->Fingerprint() == fingerprint) {
      index_ = std::make_unique<engine::CoarseIndex>(std::move(loaded).value());
      index_source_ = IndexSource::kLoaded;
      return Status::Ok();
    } else if (loaded->dims() == length || loaded->size() == 0) {
      // Bring the stored index up to date: motions removed or added since it was saved.
      const std::unordered_set<int64_t> now(ids_.begin(), ids_.end());
      int added = 0, removed = 0;
      Status status;
      for (size_t i = 0; i < ids_.size() && status.ok(); ++i) {
        if (!loaded->Contains(ids_[i])) {
          status = loaded->Add(ids_[i], points.row(static_cast<Eigen::Index>(i)).transpose());
          ++added;
        }
      }
      // Removed motions: CoarseIndex lists no ids, but ids are AUTOINCREMENT from 1, so probing
      // ids upwards (O(1) each) finds every indexed id that is no longer stored. The bound only
      // guards against a stored index holding ids the archive never gave out (then: rebuild).
      const int64_t probe_limit =
          (ids_.empty() ? 0 : ids_.back()) + 16 * static_cast<int64_t>(loaded->size()) + 4096;
      for (int64_t id = 1;
           status.ok() && loaded->size() > static_cast<int>(ids_.size()) && id <= probe_limit;
           ++id) {
        if (!now.count(id) && loaded->Contains(id)) {
          status = loaded->Remove(id);
          ++removed;
        }
      }
      if (status.ok() && loaded->Fingerprint() == fingerprint) {
        index_ = std::make_unique<engine::CoarseIndex>(std::move(loaded).value());
        index_source_ = IndexSource::kUpdated;
        index_note_ = "fingerprint differs: " + std::to_string(added) + " added, " +
                      std::to_string(removed) + " removed";
      } else {
        index_note_ = "fingerprint differs and the stored index could not be updated";
      }
    } else {
      index_note_ = "stored index has vectors of another length";
    }
  } else {
    index_note_ = "no stored index";
  }
  if (index_ == nullptr) {
    MOCAPDB_ASSIGN_OR_RETURN(engine::CoarseIndex built,
                             engine::CoarseIndex::Build(ids_, points, options_.index));
    index_ = std::make_unique<engine::CoarseIndex>(std::move(built));
    index_source_ = IndexSource::kRebuilt;
  }
  if (options_.writable) MOCAPDB_RETURN_IF_ERROR(SaveIndex());
  return Status::Ok();
}

Status SearchSession::SaveIndex() {
  StoredIndex stored;
  stored.configuration_id = current_.stored.id;
  stored.fingerprint = index_->Fingerprint();
  stored.points = index_->size();
  stored.data = index_->Serialize();
  return archive_.SaveIndex(stored);
}

namespace {

// Motions decoded at a time while the window index is built or brought up to date.
constexpr size_t kWindowChunk = 256;
// The window index's PCA is fitted to the pose rows of this many motions spread over the
// archive, every row up to kWindowSampleRows rows in all (evenly thinned beyond).
constexpr size_t kWindowSampleMotions = 64;
constexpr Eigen::Index kWindowSampleRows = 32768;

}  // namespace

Result<SearchSession::DecodedRows> SearchSession::DecodeStored(
    const std::vector<int64_t>& ids) const {
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<StoredPreparation> rows,
                           archive_.LoadPreparations(current_.stored.id, &ids, true));
  std::vector<Result<engine::Prepared>> decoded(rows.size(), Status::Internal("decode"));
  engine::ParallelFor(rows.size(), 0,
                      [&](size_t i) { decoded[i] = engine::DecodePrepared(rows[i].sequences); });
  std::vector<std::pair<int64_t, engine::Prepared>> out;
  out.reserve(rows.size());
  for (size_t i = 0; i < rows.size(); ++i) {
    if (!decoded[i].ok()) {
      return decoded[i].status().WithContext(archive_.path().string() + ": motion " +
                                             std::to_string(rows[i].motion_id));
    }
    out.emplace_back(rows[i].motion_id, std::move(decoded[i]).value());
  }
  return out;
}

Status SearchSession::DecodeChunks(const std::vector<int64_t>& ids,
                                   const std::function<Status(const DecodedRows&)>& each) const {
  for (size_t b = 0; b < ids.size(); b += kWindowChunk) {
    const std::vector<int64_t> chunk(
        ids.begin() + static_cast<std::ptrdiff_t>(b),
        ids.begin() + static_cast<std::ptrdiff_t>(std::min(ids.size(), b + kWindowChunk)));
    MOCAPDB_ASSIGN_OR_RETURN(const DecodedRows decoded, DecodeStored(chunk));
    MOCAPDB_RETURN_IF_ERROR(each(decoded));
  }
  return Status::Ok();
}

Status SearchSession::DecodeInChunks(
    const std::vector<int64_t>& ids,
    const std::function<Status(int64_t, const engine::Prepared&)>& each) const {
  return DecodeChunks(ids, [&](const DecodedRows& decoded) {
    for (const auto& [id, prepared] : decoded) MOCAPDB_RETURN_IF_ERROR(each(id, prepared));
    return Status::Ok();
  });
}

Result<engine::FeatureMatrix> SearchSession::SampleRows(
    const std::vector<int64_t>& ids, int dims,
    const std::function<engine::FeatureMatrix(const engine::Prepared&)>& rows_of) const {
  std::vector<int64_t> sample_ids;
  const size_t every = std::max<size_t>(1, ids.size() / kWindowSampleMotions);
  for (size_t i = 0; i < ids.size(); i += every) sample_ids.push_back(ids[i]);
  std::vector<engine::FeatureMatrix> parts;
  {
    MOCAPDB_ASSIGN_OR_RETURN(const DecodedRows sample, DecodeStored(sample_ids));
    for (const auto& [id, p] : sample) parts.push_back(rows_of(p));
  }
  Eigen::Index total = 0;
  for (const engine::FeatureMatrix& part : parts) total += part.rows();
  const Eigen::Index stride =
      std::max<Eigen::Index>(1, (total + kWindowSampleRows - 1) / kWindowSampleRows);
  engine::FeatureMatrix rows((total + stride - 1) / stride, dims);
  Eigen::Index n = 0, seen = 0;
  for (const engine::FeatureMatrix& part : parts) {
    for (Eigen::Index r = 0; r < part.rows(); ++r, ++seen) {
      if (seen % stride == 0 && n < rows.rows()) rows.row(n++) = part.row(r);
    }
  }
  return engine::FeatureMatrix(rows.topRows(n));
}

const uint64_t* SearchSession::SummaryHashOf(int64_t id) const {
  const auto it = std::lower_bound(ids_.begin(), ids_.end(), id);
  if (it == ids_.end() || *it != id) return nullptr;
  return &summary_hashes_[static_cast<size_t>(it - ids_.begin())];
}

Status SearchSession::BuildWindowIndex() {
  MOCAPDB_ASSIGN_OR_RETURN(
      const engine::FeatureMatrix rows,
      SampleRows(ids_, pose_dims_, [](const engine::Prepared& p) { return p.poses.features; }));
  MOCAPDB_ASSIGN_OR_RETURN(
      engine::WindowIndex built,
      engine::WindowIndex::Build(
          rows, options_.windows, [&](const engine::WindowIndex::MotionSink& sink) {
            return DecodeInChunks(ids_, [&](int64_t id, const engine::Prepared& p) {
              return sink(id, *SummaryHashOf(id), p.poses);
            });
          }));
  windows_ = std::make_unique<engine::WindowIndex>(std::move(built));
  window_source_ = IndexSource::kRebuilt;
  return Status::Ok();
}

Status SearchSession::LoadWindowScales(int scale) {
  const int first = scale < 0 ? 0 : scale;
  const int last = scale < 0 ? windows_->scales() - 1 : scale;
  for (int s = first; s <= last; ++s) {
    if (windows_->ScaleLoaded(s)) continue;
    Result<StoredIndex> part = archive_.LoadWindowIndexPart(current_.stored.id, 1 + s);
    if (!part.ok() && !part.status().IsNotFound()) return part.status();
    if (!part.ok() || part->fingerprint != window_stored_fingerprint_) {
      return Status::Corruption(
          "window index",
          "scale " + std::to_string(s) + (part.ok() ? " is of another save" : " is missing"));
    }
    MOCAPDB_RETURN_IF_ERROR(windows_->LoadScale(s, part->data));
  }
  return Status::Ok();
}

Status SearchSession::EnsureWindowIndex() { return EnsureWindowIndex(-1); }

Status SearchSession::EnsureWindowIndex(int scale) {
  if (ids_.empty() || pose_dims_ == 0) return Status::Ok();
  const uint64_t expected = engine::WindowIndex::FingerprintOf(ids_, summary_hashes_);
  const int64_t config_id = current_.stored.id;
  bool changed = false;
  if (windows_ == nullptr) {
    Result<StoredIndex> stored = archive_.LoadWindowIndexPart(config_id, 0);
    if (!stored.ok() && !stored.status().IsNotFound()) return stored.status();
    if (!stored.ok()) {
      window_note_ = "no stored window index";
    } else {
      Result<engine::WindowIndex> loaded =
          engine::WindowIndex::Deserialize(stored->data, options_.windows.index);
      if (!loaded.ok()) {
        window_note_ = "stored window index is corrupt: " + std::string(loaded.status().message());
      } else if (loaded->pose_dims() != pose_dims_ ||
                 loaded->options().min_window != options_.windows.min_window ||
                 loaded->options().scales != options_.windows.scales ||
                 loaded->options().segments != options_.windows.segments) {
        window_note_ = "stored window index has other windows or rows";
      } else {
        windows_ = std::make_unique<engine::WindowIndex>(std::move(loaded).value());
        window_stored_fingerprint_ = stored->fingerprint;
        window_source_ = IndexSource::kLoaded;
        window_note_.clear();
      }
    }
  }
  // Loads the stored scales asked for; damaged ones drop windows_ (rebuilt below).
  const auto load_scales = [&](int which) -> Status {
    Status scales = LoadWindowScales(which);
    if (scales.ok() || !scales.IsCorruption()) return scales;
    window_note_ = "stored window index is corrupt: " + std::string(scales.message());
    windows_.reset();
    return Status::Ok();
  };
  if (windows_ != nullptr && windows_->Fingerprint() != expected) {
    // Bring it up to date: motions removed, stored again with other frames, or added. Every
    // scale changes, so every scale is loaded first.
    MOCAPDB_RETURN_IF_ERROR(load_scales(-1));
  }
  if (windows_ != nullptr && windows_->Fingerprint() != expected) {
    int removed = 0, redone = 0;
    for (int64_t id : windows_->MotionIds()) {
      const uint64_t* hash = SummaryHashOf(id);
      if (hash != nullptr && *hash == windows_->ContentHash(id)) continue;
      MOCAPDB_RETURN_IF_ERROR(windows_->Remove(id));
      ++(hash == nullptr ? removed : redone);
    }
    std::vector<int64_t> add;
    for (int64_t id : ids_) {
      if (!windows_->Contains(id)) add.push_back(id);
    }
    const int added = static_cast<int>(add.size()) - redone;
    if (add.size() * 2 > ids_.size()) {
      windows_.reset();  // mostly new: a fresh build is faster and refits the PCA
    } else {
      MOCAPDB_RETURN_IF_ERROR(DecodeInChunks(add, [&](int64_t id, const engine::Prepared& p) {
        return windows_->Add(id, *SummaryHashOf(id), p.poses);
      }));
      window_source_ = IndexSource::kUpdated;
    }
    window_note_ = "fingerprint differs: " + std::to_string(added) + " added, " +
                   std::to_string(removed) + " removed, " + std::to_string(redone) + " changed";
    changed = true;
  }
  if (windows_ != nullptr && !changed) MOCAPDB_RETURN_IF_ERROR(load_scales(scale));
  if (windows_ == nullptr) {
    MOCAPDB_RETURN_IF_ERROR(BuildWindowIndex());
    changed = true;
  }
  if (changed && options_.writable) {
    std::vector<StoredIndex> parts;
    const uint64_t fingerprint = windows_->Fingerprint();
    for (std::string& bytes : windows_->Serialize()) {
      StoredIndex part;
      part.configuration_id = config_id;
      part.fingerprint = fingerprint;
      part.points = parts.empty() ? windows_->windows() : 0;
      part.data = std::move(bytes);
      parts.push_back(std::move(part));
    }
    MOCAPDB_RETURN_IF_ERROR(archive_.SaveWindowIndex(parts));
    window_stored_fingerprint_ = fingerprint;
  }
  return Status::Ok();
}

namespace {

size_t PreparedBytes(const engine::Prepared& p) {
  auto sequence = [](const engine::FeatureSequence& s) {
    return static_cast<size_t>(s.features.size()) * sizeof(float) + s.norms.size() * sizeof(float) +
           s.frames.size() * sizeof(int);
  };
  return sizeof(engine::Prepared) + sequence(p.poses) + sequence(p.features) +
         p.joints.size() * sizeof(int);
}

}  // namespace

Result<std::vector<std::shared_ptr<const engine::Prepared>>> SearchSession::Sequences(
    const std::vector<int64_t>& ids) {
  const uint64_t tick = ++cache_tick_;
  std::vector<int64_t> load;
  std::unordered_map<int64_t, std::shared_ptr<const engine::Prepared>> loaded;
  for (int64_t id : ids) {
    auto it = cache_.find(id);
    if (it == cache_.end()) {
      load.push_back(id);
    } else {
      it->second.last_use = tick;
    }
  }
  if (!load.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(auto decoded, DecodeStored(load));
    for (auto& [id, prepared] : decoded) {
      loaded[id] = std::make_shared<const engine::Prepared>(std::move(prepared));
    }
  }
  std::vector<std::shared_ptr<const engine::Prepared>> out;
  out.reserve(ids.size());
  for (int64_t id : ids) {
    auto hit = cache_.find(id);
    if (hit != cache_.end()) {
      out.push_back(hit->second.prepared);
      continue;
    }
    auto fresh = loaded.find(id);
    if (fresh == loaded.end()) {
      return Status::Internal(archive_.path().string(),
                              "motion " + std::to_string(id) + " has no prepared row");
    }
    out.push_back(fresh->second);
  }
  // Keep what fits the budget: the new rows, then drop the least recently used. The caller's
  // `out` holds its own references, so dropping entries it uses is safe.
  for (auto& [id, prepared] : loaded) {
    const size_t bytes = PreparedBytes(*prepared);
    cache_[id] = CacheEntry{std::move(prepared), bytes, tick};
    cache_total_ += bytes;
  }
  if (cache_total_ > options_.cache_bytes) {
    std::vector<std::pair<uint64_t, int64_t>> by_age;
    by_age.reserve(cache_.size());
    for (const auto& [id, entry] : cache_) by_age.emplace_back(entry.last_use, id);
    std::sort(by_age.begin(), by_age.end());
    for (const auto& [use, id] : by_age) {
      if (cache_total_ <= options_.cache_bytes) break;
      auto it = cache_.find(id);
      cache_total_ -= it->second.bytes;
      cache_.erase(it);
    }
  }
  return out;
}

int DefaultCandidates(int k, size_t layout_motions) {
  const int by_size = static_cast<int>(
      std::ceil(kCandidatesPerSqrtMotion * std::sqrt(static_cast<double>(layout_motions))));
  return std::max({kCandidatesFloor, kCandidatesPerK * k, by_size});
}

int DefaultPartialCandidates(int k, size_t layout_motions) {
  return 2 * DefaultCandidates(k, layout_motions);
}

int DefaultAmssCandidates(int k, size_t layout_motions) {
  return 2 * DefaultCandidates(k, layout_motions);
}

int DefaultPartialAmssCandidates(int k, size_t layout_motions) {
  return 2 * DefaultCandidates(k, layout_motions);
}

Result<std::vector<int64_t>> SearchSession::AmssCandidates(
    const engine::Prepared& query, const std::vector<int64_t>& pool,
    const std::vector<int64_t>& layout_ids, int want, int threads,
    const engine::AmssSubsequenceOptions* partial, int* shorter_left_out) {
  const int dims = query.poses.dims();
  auto axes = amss_axes_.find(dims);
  if (axes == amss_axes_.end()) {
    MOCAPDB_ASSIGN_OR_RETURN(const engine::FeatureMatrix rows,
                             SampleRows(layout_ids, dims, [](const engine::Prepared& p) {
                               return engine::FrameDifferences(p.poses);
                             }));
    axes = amss_axes_.emplace(dims, engine::AmssSketchAxes(rows, engine::kAmssSketchDims)).first;
  }
  // Sketches the pool lacks: from cached sequences, the rest decoded in chunks without caching
  // them (a scan of the archive would only flush the sequence cache). They are kept for the next
  // queries while SessionOptions::amss_sketch_bytes allows, else only for this one (`made_now`).
  std::vector<int64_t> from_cache, from_rows;
  for (int64_t id : pool) {
    if (amss_sketches_.count(id) > 0) continue;
    (cache_.count(id) > 0 ? from_cache : from_rows).push_back(id);
  }
  std::unordered_map<int64_t, std::shared_ptr<const engine::AmssSketchMatrix>> made_now;
  const auto add_sketches = [&](const std::vector<int64_t>& ids,
                                const std::vector<const engine::FeatureSequence*>& poses) {
    std::vector<std::shared_ptr<const engine::AmssSketchMatrix>> made(ids.size());
    engine::ParallelFor(ids.size(), threads, [&](size_t i) {
      made[i] = std::make_shared<const engine::AmssSketchMatrix>(
          engine::AmssSketch(*poses[i], axes->second));
    });
    for (size_t i = 0; i < ids.size(); ++i) {
      const size_t bytes = static_cast<size_t>(made[i]->size()) * sizeof(float);
      if (amss_sketch_bytes_ + bytes <= options_.amss_sketch_bytes) {
        amss_sketch_bytes_ += bytes;
        amss_sketches_[ids[i]] = std::move(made[i]);
      } else {
        made_now[ids[i]] = std::move(made[i]);
      }
    }
  };
  {
    std::vector<const engine::FeatureSequence*> poses;
    for (int64_t id : from_cache) poses.push_back(&cache_.at(id).prepared->poses);
    add_sketches(from_cache, poses);
  }
  MOCAPDB_RETURN_IF_ERROR(DecodeChunks(from_rows, [&](const DecodedRows& decoded) {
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
    auto it = amss_sketches_.find(id);
    if (it == amss_sketches_.end()) {
      it = made_now.find(id);
      if (it == made_now.end()) continue;  // no stored row: Sequences reports it later
    }
    if (partial != nullptr && it->second->rows() < q.rows()) {
      ++*shorter_left_out;  // shorter than the query: the scan would skip it
      continue;
    }
    sketches.push_back(it->second.get());
    ids.push_back(id);
  }
  std::vector<double> estimate(ids.size());
  const engine::AmssBandOptions band;
  engine::ParallelFor(ids.size(), threads, [&](size_t i) {
    estimate[i] = partial != nullptr ? engine::AmssSubsequenceEstimate(q, *sketches[i], *partial)
                                     : engine::AmssBandEstimate(q, *sketches[i], band);
  });
  std::vector<size_t> order(ids.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  const size_t keep = std::min(order.size(), static_cast<size_t>(std::max(want, 0)));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep), order.end(),
                    [&](size_t a, size_t b) {
                      return estimate[a] != estimate[b] ? estimate[a] > estimate[b]
                                                        : ids[a] < ids[b];
                    });
  std::vector<int64_t> out;
  out.reserve(keep);
  for (size_t i = 0; i < keep; ++i) out.push_back(ids[order[i]]);
  return out;
}

Result<SearchResult> SearchSession::Query(const Motion& clip, const QueryOptions& options,
                                          int64_t exclude_id) {
  const auto start = Clock::now();
  if (clip.frame_count < 2) {
    return Status::InvalidArgument(
        "query", "the query has " + std::to_string(clip.frame_count) + " frame" +
                     (clip.frame_count == 1 ? "" : "s") + ": " +
                     std::string(engine::MeasureName(options.measure)) +
                     " needs at least 2 (AMSS compares frame differences; a single pose gives "
                     "A-LTK and DTW no motion to compare)");
  }
  MOCAPDB_ASSIGN_OR_RETURN(engine::Prepared prepared, PrepareClip(clip));
  Result<SearchResult> result = Run(prepared, options, exclude_id, MsSince(start));
  if (result.ok()) {
    result->comparison = PreparationFor(clip.skeleton, current_.config.prepare).comparison;
  }
  return result;
}

Result<SearchResult> SearchSession::QueryStored(int64_t id, int first_frame, int last_frame,
                                                const QueryOptions& options) {
  const auto start = Clock::now();
  MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, archive_.Info(id));
  if (first_frame < 0) {
    if (info.frame_count < 2) {
      Motion stub;
      stub.frame_count = info.frame_count;
      return Query(stub, options, id);  // the frame-count error, worded once
    }
    Result<std::vector<std::shared_ptr<const engine::Prepared>>> stored = Sequences({id});
    if (stored.ok()) {
      Result<SearchResult> result = Run(*stored->front(), options, id, MsSince(start));
      if (result.ok()) {
        // What the stored motion was compared as depends on its rig (PreparationFor).
        Result<Motion> motion = archive_.Load(id);
        if (!motion.ok()) return motion.status();
        result->comparison = PreparationFor(motion->skeleton, current_.config.prepare).comparison;
      }
      return result;
    }
    if (stored.status().code() != StatusCode::kInternal) return stored.status();
    // No stored row (a stale archive): prepare it now; Run then reports the staleness.
  }
  MOCAPDB_ASSIGN_OR_RETURN(Motion motion, archive_.Load(id));
  if (first_frame >= 0) {
    MOCAPDB_ASSIGN_OR_RETURN(motion, SliceFrames(motion, first_frame, last_frame));
  }
  return Query(motion, options, id);
}

Status SearchSession::CheckCurrent() const {
  if (missing_ == 0) return Status::Ok();
  const std::string path = archive_.path().string();
  return Status::NotSupported(
      path, std::to_string(missing_) + " of " + std::to_string(motion_count_) +
                " motions have no prepared sequences for the current configuration " +
                std::to_string(current_.stored.id) + ": run `mocapdb reindex " + path + "`");
}

Result<engine::MatchScore> SearchSession::CompareStored(int64_t a, int64_t b,
                                                        engine::Measure measure,
                                                        const engine::PartialOptions* partial) {
  MOCAPDB_ASSIGN_OR_RETURN(std::shared_ptr<const engine::Prepared> query, StoredSequences(a));
  Result<engine::MatchScore> r = Compare(*query, b, measure, partial, /*want_path=*/false);
  if (!r.ok() && r.status().IsInvalidArgument()) {
    return r.status().WithContext("motions " + std::to_string(a) + " and " + std::to_string(b));
  }
  return r;
}

Result<engine::MatchScore> SearchSession::Compare(const engine::Prepared& query, int64_t b,
                                                  engine::Measure measure,
                                                  const engine::PartialOptions* partial,
                                                  bool want_path) {
  MOCAPDB_ASSIGN_OR_RETURN(std::shared_ptr<const engine::Prepared> motion, StoredSequences(b));
  const engine::FeatureSequence& q = engine::SequenceFor(query, measure);
  const engine::FeatureSequence& m = engine::SequenceFor(*motion, measure);
  if (q.dims() != m.dims()) {
    return Status::InvalidArgument(
        "different joint layouts (" + std::to_string(query.poses.dims()) + " and " +
        std::to_string(motion->poses.dims()) +
        " values per pose): motions of different rigs are not comparable");
  }
  engine::ScoreOptions score_options;
  score_options.want_path = want_path;
  if (partial == nullptr) return engine::ScoreSequences(measure, q, m, score_options);
  return engine::PartialMatch(measure, q, m, *partial, score_options);
}

Result<engine::Prepared> SearchSession::PrepareClip(const Motion& clip) const {
  const MotionPreparation how = PreparationFor(clip.skeleton, current_.config.prepare);
  Result<engine::Prepared> prepared = engine::Prepare(clip, how.options);
  if (!prepared.ok()) return prepared.status().WithContext("query");
  return prepared;
}

Result<std::shared_ptr<const engine::Prepared>> SearchSession::StoredSequences(int64_t id) {
  MOCAPDB_RETURN_IF_ERROR(archive_.Info(id).status());
  MOCAPDB_RETURN_IF_ERROR(CheckCurrent());
  MOCAPDB_ASSIGN_OR_RETURN(auto sequences, Sequences({id}));
  return sequences.front();
}

Result<SearchResult> SearchSession::Run(const engine::Prepared& query, const QueryOptions& options,
                                        int64_t exclude_id, double prepare_ms) {
  const auto start = Clock::now() - std::chrono::duration_cast<Clock::duration>(
                                        std::chrono::duration<double, std::milli>(prepare_ms));
  if (options.k < 1) {
    return Status::InvalidArgument("query",
                                   "k must be at least 1, got " + std::to_string(options.k));
  }
  if (options.candidates < 0) {
    return Status::InvalidArgument(
        "query", "candidates must be >= 0, got " + std::to_string(options.candidates));
  }
  MOCAPDB_RETURN_IF_ERROR(CheckCurrent());
  // The motions comparable with the query: those of its layout (values per pose row).
  const std::vector<int64_t>* layout_ids = &ids_;
  const engine::CoarseIndex* layout_index = index_.get();
  if (pose_dims_ > 0 && query.poses.dims() != pose_dims_) {
    auto it = other_layouts_.find(query.poses.dims());
    if (it == other_layouts_.end()) {
      // Pose rows hold 3 values per joint plus the same extension columns (root trajectory)
      // for every motion of one configuration.
      const int extra = query.poses.dims() - 3 * static_cast<int>(query.joints.size());
      return Status::InvalidArgument(
          "query", "query has " + std::to_string(query.joints.size()) +
                       " joints selected, the archive's configuration uses " +
                       std::to_string((pose_dims_ - extra) / 3) +
                       (other_layouts_.empty() ? "" : " (or another rig's count)") +
                       ": no stored motion has the query's joint layout");
    }
    layout_ids = &it->second.ids;
    layout_index = it->second.index.get();
  }
  SearchResult result;
  result.query_frames = query.poses.source_frames;
  result.timing.prepare_ms = prepare_ms;

  // 1. The metadata filter.
  auto t = Clock::now();
  std::vector<int64_t> passed;
  const bool filtered = options.where.find_first_not_of(" \t\r\n") != std::string::npos;
  if (filtered) {
    MOCAPDB_ASSIGN_OR_RETURN(std::vector<int64_t> listed, archive_.ListIds(options.where));
    for (int64_t id : listed) {
      if (id != exclude_id && layout_index->Contains(id)) passed.push_back(id);
      if (!layout_index->Contains(id)) ++result.other_layouts;
    }
  } else {
    for (int64_t id : *layout_ids) {
      if (id != exclude_id) passed.push_back(id);
    }
    result.other_layouts =
        static_cast<int>(motion_count_ - missing_) - static_cast<int>(layout_ids->size());
  }
  result.passed_filter = static_cast<int>(passed.size());
  result.timing.filter_ms = MsSince(t);

  // 2. The coarse filter (whole-motion queries on large filter results only).
  t = Clock::now();
  std::vector<int64_t> candidates;
  const size_t all_limit =
      static_cast<size_t>(std::max(kAllMotionsFloor, kAllMotionsPerK * options.k));
  const bool small = options.exact || passed.size() <= all_limit;
  int shorter_left_out = 0;  // partial: motions the window index or the estimate left out (length)
  // Partial AMSS: the subsequence estimate on the sketches, not the window index (which does not
  // predict AMSS ranks 2-10; engine/amss_subsequence.h).
  const bool amss_estimate = options.partial && options.measure == engine::Measure::kAmss &&
                             options.partial_amss_filter == PartialAmssFilter::kSubsequenceEstimate;
  bool windowed = options.partial && !amss_estimate && !small && layout_index == index_.get() &&
                  query.poses.length() >= options_.windows.min_window;
  if (windowed) {
    MOCAPDB_RETURN_IF_ERROR(
        EnsureWindowIndex(engine::WindowScaleOf(options_.windows, query.poses.length())));
    windowed = windows_ != nullptr;
  }
  if (windowed) {
    const int want = options.candidates > 0
                         ? options.candidates
                         : DefaultPartialCandidates(options.k, layout_ids->size());
    std::unordered_set<int64_t> keep;
    if (filtered) keep.insert(passed.begin(), passed.end());
    MOCAPDB_ASSIGN_OR_RETURN(const auto hits,
                             windows_->NearestMotions(query.poses, want, [&](int64_t id) {
                               return id != exclude_id && (!filtered || keep.count(id) > 0);
                             }));
    for (const auto& [id, distance] : hits) candidates.push_back(id);
    result.coarse_filter = "window index";
    // The window index leaves out motions shorter than the query: counted as the scan would.
    for (int64_t id : passed) {
      if (windows_->Contains(id) && windows_->Rows(id) < query.poses.length()) ++shorter_left_out;
    }
  } else if (!small && options.measure == engine::Measure::kAmss &&
             (amss_estimate || !options.partial)) {
    // AMSS: an estimate of every passing motion (the summaries do not predict AMSS), the
    // subsequence one for partial queries, the banded one for whole motions.
    const int want = options.candidates > 0 ? options.candidates
                     : options.partial ? DefaultPartialAmssCandidates(options.k, layout_ids->size())
                                       : DefaultAmssCandidates(options.k, layout_ids->size());
    if (static_cast<size_t>(want) >= passed.size()) {
      candidates = std::move(passed);  // the estimate could only cost time
    } else {
      MOCAPDB_ASSIGN_OR_RETURN(
          candidates,
          AmssCandidates(query, passed, *layout_ids, want, options.threads,
                         options.partial ? &options.partial_amss : nullptr, &shorter_left_out));
      result.coarse_filter = options.partial ? "subsequence AMSS estimate" : "banded AMSS estimate";
    }
  } else if (options.partial || small) {
    candidates = std::move(passed);
  } else {
    const int want = options.candidates > 0 ? options.candidates
                                            : DefaultCandidates(options.k, layout_ids->size());
    const Eigen::VectorXf summary = engine::SummaryVector(query.poses, current_.config.summary);
    std::unordered_set<int64_t> keep;
    if (filtered) keep.insert(passed.begin(), passed.end());
    const auto hits = layout_index->KnnFiltered(summary, want, [&](int64_t id) {
      return id != exclude_id && (!filtered || keep.count(id) > 0);
    });
    for (const auto& [id, distance] : hits) candidates.push_back(id);
    result.coarse_filter = "coarse index";
  }
  result.timing.coarse_ms = MsSince(t);

  // 3. Exact rerank.
  t = Clock::now();
  MOCAPDB_ASSIGN_OR_RETURN(auto sequences, Sequences(candidates));
  const engine::FeatureSequence& q = engine::SequenceFor(query, options.measure);
  engine::ScoreOptions score_options;
  score_options.want_path = options.want_path;
  std::vector<engine::MatchScore> scores;
  std::vector<char> scored(candidates.size(), 1);
  if (options.partial) {
    scores.resize(candidates.size());
    const int query_frames = q.source_frames > 0 ? q.source_frames : q.frames.back() + 1;
    std::vector<Status> errors(candidates.size());
    engine::ParallelFor(candidates.size(), options.threads, [&](size_t i) {
      const engine::FeatureSequence& m = engine::SequenceFor(*sequences[i], options.measure);
      const int frames = m.source_frames > 0 ? m.source_frames : m.frames.back() + 1;
      if (frames < query_frames || m.empty()) {
        scored[i] = 0;
        return;
      }
      Result<engine::MatchScore> r =
          engine::PartialMatch(options.measure, q, m, options.partial_options, score_options);
      if (r.ok()) {
        scores[i] = std::move(r).value();
      } else {
        errors[i] = r.status();
        scored[i] = 0;
      }
    });
    for (const Status& s : errors) {
      if (!s.ok() && !s.IsInvalidArgument()) return s;
    }
    for (size_t i = 0; i < errors.size(); ++i) {
      if (!errors[i].ok()) return errors[i].WithContext("motion " + std::to_string(candidates[i]));
    }
    for (char s : scored) result.skipped_short += s ? 0 : 1;
  } else {
    std::vector<const engine::FeatureSequence*> ptrs;
    ptrs.reserve(candidates.size());
    for (const auto& p : sequences) ptrs.push_back(&engine::SequenceFor(*p, options.measure));
    scores = engine::ScoreBatch(options.measure, q, ptrs, score_options, options.threads);
  }
  result.candidates = static_cast<int>(candidates.size()) - result.skipped_short;
  result.skipped_short += shorter_left_out;
  std::vector<size_t> order;
  for (size_t i = 0; i < candidates.size(); ++i) {
    if (scored[i]) order.push_back(i);
  }
  const size_t top = std::min(order.size(), static_cast<size_t>(options.k));
  std::partial_sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(top), order.end(),
                    [&](size_t a, size_t b) {
                      if (scores[a].score != scores[b].score) {
                        return scores[a].score > scores[b].score;
                      }
                      return candidates[a] < candidates[b];
                    });
  order.resize(top);
  for (size_t i : order) {
    MOCAPDB_ASSIGN_OR_RETURN(MotionInfo info, archive_.Info(candidates[i]));
    SearchHit hit;
    hit.motion_id = candidates[i];
    hit.name = std::move(info.name);
    hit.labels = std::move(info.labels);
    hit.score = std::move(scores[i]);
    result.hits.push_back(std::move(hit));
  }
  result.timing.rerank_ms = MsSince(t);
  result.timing.total_ms = MsSince(start);
  return result;
}

Result<ReindexReport> SearchSession::Reindex(const ReindexOptions& options) {
  const auto start = Clock::now();
  if (!options_.writable) {
    return Status::NotSupported(archive_.path().string(), "reindex needs a writable archive");
  }
  const int64_t config_id = current_.stored.id;
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int64_t> missing,
                           archive_.MissingPreparations(config_id));
  ReindexReport report;
  report.motions = motion_count_;
  report.up_to_date = motion_count_ - static_cast<int64_t>(missing.size());
  const size_t batch = static_cast<size_t>(std::max(1, options.batch));
  for (size_t begin = 0; begin < missing.size(); begin += batch) {
    const size_t end = std::min(missing.size(), begin + batch);
    std::vector<Result<Motion>> motions;
    for (size_t i = begin; i < end; ++i) motions.push_back(archive_.Load(missing[i]));
    std::vector<Result<PreparedForStorage>> prepared(motions.size(), Status::Internal("reindex"));
    engine::ParallelFor(motions.size(), options.threads, [&](size_t i) {
      if (!motions[i].ok()) {
        prepared[i] = motions[i].status();
        return;
      }
      prepared[i] = PrepareForStorage(*motions[i], current_.config, config_id);
    });
    std::vector<StoredPreparation> rows;
    for (size_t i = 0; i < prepared.size(); ++i) {
      const int64_t id = missing[begin + i];
      if (!prepared[i].ok()) {
        const std::string name = motions[i].ok() ? " (" + motions[i]->name + ")" : "";
        report.failures.push_back("motion " + std::to_string(id) + name + ": " +
                                  std::string(prepared[i].status().message()));
        continue;
      }
      prepared[i]->row.motion_id = id;
      rows.push_back(std::move(prepared[i]->row));
    }
    MOCAPDB_RETURN_IF_ERROR(archive_.PutPreparations(rows));
    report.prepared += static_cast<int64_t>(rows.size());
    if (options.progress) options.progress(static_cast<int64_t>(end), missing.size());
  }
  cache_.clear();
  cache_total_ = 0;
  MOCAPDB_RETURN_IF_ERROR(LoadIndex());
  report.index_points = index_->size();
  MOCAPDB_RETURN_IF_ERROR(EnsureWindowIndex());
  report.window_points = windows_ != nullptr ? windows_->windows() : 0;
  report.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return report;
}

}  // namespace mocapdb::search
