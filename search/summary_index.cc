// The summaries' coarse index: see summary_index.h.
#include "search/summary_index.h"

#include <algorithm>
#include <cmath>
#include <unordered_set>
#include <utility>

namespace mocapdb::search {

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

Result<std::unique_ptr<SummaryIndex>> SummaryIndex::Open(Archive* archive, int64_t configuration_id,
                                                         const engine::SummaryOptions& summary,
                                                         const engine::CoarseIndexOptions& options,
                                                         bool writable) {
  MOCAPDB_RETURN_IF_ERROR(engine::ValidateCoarseIndexOptions(options));
  std::unique_ptr<SummaryIndex> out(new SummaryIndex());
  out->summary_ = summary;
  out->options_ = options;
  out->configuration_id_ = configuration_id;
  MOCAPDB_ASSIGN_OR_RETURN(std::vector<StoredPreparation> rows,
                           archive->LoadPreparations(configuration_id, nullptr, false));
  MOCAPDB_ASSIGN_OR_RETURN(const std::vector<int64_t> missing,
                           archive->MissingPreparations(configuration_id));
  out->missing_ = static_cast<int64_t>(missing.size());
  out->stored_ = static_cast<int64_t>(rows.size());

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
  // Values per pose dimension in a summary vector.
  const int blocks = engine::SummaryLength(summary, 1);
  for (const auto& [len, members] : by_length) {
    if (len == length) continue;
    Other other;
    Eigen::MatrixXf layout_points(static_cast<Eigen::Index>(members.size()), len);
    for (size_t k = 0; k < members.size(); ++k) {
      other.layout.ids.push_back(rows[members[k]].motion_id);
      layout_points.row(static_cast<Eigen::Index>(k)) =
          Eigen::Map<const Eigen::RowVectorXf>(rows[members[k]].summary.data(), len);
    }
    MOCAPDB_ASSIGN_OR_RETURN(engine::CoarseIndex built,
                             engine::CoarseIndex::Build(other.layout.ids, layout_points, options));
    other.index = std::make_unique<engine::CoarseIndex>(std::move(built));
    other.layout.index = other.index.get();
    other.layout.pose_dims = blocks > 0 ? len / blocks : 0;
    const int dims = other.layout.pose_dims;
    out->others_[dims] = std::move(other);
  }
  Eigen::MatrixXf points(static_cast<Eigen::Index>(main_size), length);
  out->main_.ids.reserve(main_size);
  out->main_hashes_.reserve(main_size);
  for (size_t i : by_length.empty() ? std::vector<size_t>{} : by_length[length]) {
    points.row(static_cast<Eigen::Index>(out->main_.ids.size())) =
        Eigen::Map<const Eigen::RowVectorXf>(rows[i].summary.data(), length);
    out->main_.ids.push_back(rows[i].motion_id);
    out->main_hashes_.push_back(
        engine::SummaryHash(rows[i].summary.data(), rows[i].summary.size()));
  }
  out->main_.pose_dims = blocks > 0 ? length / blocks : 0;
  out->main_.main = true;
  MOCAPDB_RETURN_IF_ERROR(out->LoadMain(archive, points, length));
  out->main_.index = out->index_.get();
  // A stored index loaded as it was is saved already: saving it again would rewrite its bytes
  // (a write transaction per query, the whole index in a server's WAL).
  if (writable && out->source_ != IndexSource::kLoaded) {
    StoredIndex stored;
    stored.configuration_id = configuration_id;
    stored.fingerprint = out->index_->Fingerprint();
    stored.points = out->index_->size();
    stored.data = out->index_->Serialize();
    MOCAPDB_RETURN_IF_ERROR(archive->SaveIndex(stored));
  }
  return out;
}

Status SummaryIndex::LoadMain(Archive* archive, const Eigen::MatrixXf& points, int length) {
  const uint64_t fingerprint = engine::CoarseIndex::FingerprintOf(main_.ids, points);
  Result<StoredIndex> stored = archive->LoadIndex(configuration_id_);
  index_.reset();
  note_.clear();
  if (!stored.ok() && !stored.status().IsNotFound()) return stored.status();
  if (stored.ok()) {
    Result<engine::CoarseIndex> loaded = engine::CoarseIndex::Deserialize(stored->data, options_);
    if (!loaded.ok()) {
      note_ = "stored index is corrupt: " + std::string(loaded.status().message());
    } else if (stored->fingerprint == fingerprint && loaded->Fingerprint() == fingerprint) {
      index_ = std::make_unique<engine::CoarseIndex>(std::move(loaded).value());
      source_ = IndexSource::kLoaded;
      main_.index = index_.get();
      return Status::Ok();
    } else if (loaded->dims() == length || loaded->size() == 0) {
      // Bring the stored index up to date: motions removed or added since it was saved.
      const std::unordered_set<int64_t> now(main_.ids.begin(), main_.ids.end());
      int added = 0, removed = 0;
      Status status;
      for (size_t i = 0; i < main_.ids.size() && status.ok(); ++i) {
        if (!loaded->Contains(main_.ids[i])) {
          status = loaded->Add(main_.ids[i], points.row(static_cast<Eigen::Index>(i)).transpose());
          ++added;
        }
      }
      // Removed motions: CoarseIndex lists no ids, but ids are AUTOINCREMENT from 1, so probing
      // ids upwards (O(1) each) finds every indexed id that is no longer stored. The bound only
      // guards against a stored index holding ids the archive never gave out (then: rebuild).
      const int64_t probe_limit = (main_.ids.empty() ? 0 : main_.ids.back()) +
                                  16 * static_cast<int64_t>(loaded->size()) + 4096;
      for (int64_t id = 1;
           status.ok() && loaded->size() > static_cast<int>(main_.ids.size()) && id <= probe_limit;
           ++id) {
        if (!now.count(id) && loaded->Contains(id)) {
          status = loaded->Remove(id);
          ++removed;
        }
      }
      if (status.ok() && loaded->Fingerprint() == fingerprint) {
        index_ = std::make_unique<engine::CoarseIndex>(std::move(loaded).value());
        source_ = IndexSource::kUpdated;
        note_ = "fingerprint differs: " + std::to_string(added) + " added, " +
                std::to_string(removed) + " removed";
      } else {
        note_ = "fingerprint differs and the stored index could not be updated";
      }
    } else {
      note_ = "stored index has vectors of another length";
    }
  } else {
    note_ = "no stored index";
  }
  if (index_ == nullptr) {
    MOCAPDB_ASSIGN_OR_RETURN(engine::CoarseIndex built,
                             engine::CoarseIndex::Build(main_.ids, points, options_));
    index_ = std::make_unique<engine::CoarseIndex>(std::move(built));
    source_ = IndexSource::kRebuilt;
  }
  return Status::Ok();
}

const Layout* SummaryIndex::Find(int pose_dims) const {
  if (main_.pose_dims == 0 || pose_dims == main_.pose_dims) return &main_;
  const auto it = others_.find(pose_dims);
  return it == others_.end() ? nullptr : &it->second.layout;
}

const uint64_t* SummaryIndex::HashOf(int64_t id) const {
  const auto it = std::lower_bound(main_.ids.begin(), main_.ids.end(), id);
  if (it == main_.ids.end() || *it != id) return nullptr;
  return &main_hashes_[static_cast<size_t>(it - main_.ids.begin())];
}

Result<Candidates> SummaryIndex::Choose(const CandidateRequest& request) {
  const Eigen::VectorXf summary = engine::SummaryVector(request.query->poses, summary_);
  std::unordered_set<int64_t> keep;
  if (request.filtered) keep.insert(request.passed->begin(), request.passed->end());
  const auto hits = request.layout->index->KnnFiltered(summary, request.want, [&](int64_t id) {
    return id != request.exclude_id && (!request.filtered || keep.count(id) > 0);
  });
  Candidates out;
  for (const auto& [id, distance] : hits) out.ids.push_back(id);
  return out;
}

}  // namespace mocapdb::search
