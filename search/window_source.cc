// The window index as a candidate source: see window_source.h.
#include "search/window_source.h"

#include <unordered_set>
#include <utility>
#include <vector>

namespace mocapdb::search {

WindowIndexSource::WindowIndexSource(SequenceStore* store, const SummaryIndex* summaries,
                                     const engine::WindowIndexOptions& options, bool writable)
    : store_(store), summaries_(summaries), options_(options), writable_(writable) {}

Status WindowIndexSource::Build() {
  MOCAPDB_ASSIGN_OR_RETURN(
      const engine::FeatureMatrix rows,
      store_->SampleRows(summaries_->main().ids, summaries_->main().pose_dims,
                         [](const engine::Prepared& p) { return p.poses.features; }));
  MOCAPDB_ASSIGN_OR_RETURN(
      engine::WindowIndex built,
      engine::WindowIndex::Build(rows, options_, [&](const engine::WindowIndex::MotionSink& sink) {
        return store_->DecodeEach(summaries_->main().ids,
                                  [&](int64_t id, const engine::Prepared& p) {
                                    return sink(id, *summaries_->HashOf(id), p.poses);
                                  });
      }));
  windows_ = std::make_unique<engine::WindowIndex>(std::move(built));
  source_ = IndexSource::kRebuilt;
  return Status::Ok();
}

Status WindowIndexSource::LoadScales(int scale) {
  const int first = scale < 0 ? 0 : scale;
  const int last = scale < 0 ? windows_->scales() - 1 : scale;
  for (int s = first; s <= last; ++s) {
    if (windows_->ScaleLoaded(s)) continue;
    Result<StoredIndex> part =
        store_->archive().LoadWindowIndexPart(store_->configuration_id(), 1 + s);
    if (!part.ok() && !part.status().IsNotFound()) return part.status();
    if (!part.ok() || part->fingerprint != stored_fingerprint_) {
      return Status::Corruption(
          "window index",
          "scale " + std::to_string(s) + (part.ok() ? " is of another save" : " is missing"));
    }
    MOCAPDB_RETURN_IF_ERROR(windows_->LoadScale(s, part->data));
  }
  return Status::Ok();
}

Status WindowIndexSource::Ensure(int scale) {
  if (summaries_->main().ids.empty() || summaries_->main().pose_dims == 0) return Status::Ok();
  const uint64_t expected =
      engine::WindowIndex::FingerprintOf(summaries_->main().ids, summaries_->main_hashes());
  const int64_t config_id = store_->configuration_id();
  bool changed = false;
  if (windows_ == nullptr) {
    Result<StoredIndex> stored = store_->archive().LoadWindowIndexPart(config_id, 0);
    if (!stored.ok() && !stored.status().IsNotFound()) return stored.status();
    if (!stored.ok()) {
      note_ = "no stored window index";
    } else {
      Result<engine::WindowIndex> loaded =
          engine::WindowIndex::Deserialize(stored->data, options_.index);
      if (!loaded.ok()) {
        note_ = "stored window index is corrupt: " + std::string(loaded.status().message());
      } else if (loaded->pose_dims() != summaries_->main().pose_dims ||
                 loaded->options().min_window != options_.min_window ||
                 loaded->options().scales != options_.scales ||
                 loaded->options().segments != options_.segments) {
        note_ = "stored window index has other windows or rows";
      } else {
        windows_ = std::make_unique<engine::WindowIndex>(std::move(loaded).value());
        stored_fingerprint_ = stored->fingerprint;
        source_ = IndexSource::kLoaded;
        note_.clear();
      }
    }
  }
  // Loads the stored scales asked for; damaged ones drop windows_ (rebuilt below).
  const auto load_scales = [&](int which) -> Status {
    Status scales = LoadScales(which);
    if (scales.ok() || !scales.IsCorruption()) return scales;
    note_ = "stored window index is corrupt: " + std::string(scales.message());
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
      const uint64_t* hash = summaries_->HashOf(id);
      if (hash != nullptr && *hash == windows_->ContentHash(id)) continue;
      MOCAPDB_RETURN_IF_ERROR(windows_->Remove(id));
      ++(hash == nullptr ? removed : redone);
    }
    std::vector<int64_t> add;
    for (int64_t id : summaries_->main().ids) {
      if (!windows_->Contains(id)) add.push_back(id);
    }
    const int added = static_cast<int>(add.size()) - redone;
    if (add.size() * 2 > summaries_->main().ids.size()) {
      windows_.reset();  // mostly new: a fresh build is faster and refits the PCA
    } else {
      MOCAPDB_RETURN_IF_ERROR(store_->DecodeEach(add, [&](int64_t id, const engine::Prepared& p) {
        return windows_->Add(id, *summaries_->HashOf(id), p.poses);
      }));
      source_ = IndexSource::kUpdated;
    }
    note_ = "fingerprint differs: " + std::to_string(added) + " added, " + std::to_string(removed) +
            " removed, " + std::to_string(redone) + " changed";
    changed = true;
  }
  if (windows_ != nullptr && !changed) MOCAPDB_RETURN_IF_ERROR(load_scales(scale));
  if (windows_ == nullptr) {
    MOCAPDB_RETURN_IF_ERROR(Build());
    changed = true;
  }
  if (changed && writable_) {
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
    MOCAPDB_RETURN_IF_ERROR(store_->archive().SaveWindowIndex(parts));
    stored_fingerprint_ = fingerprint;
  }
  return Status::Ok();
}

Result<Candidates> WindowIndexSource::Choose(const CandidateRequest& request) {
  const engine::FeatureSequence& poses = request.query->poses;
  MOCAPDB_RETURN_IF_ERROR(Ensure(engine::WindowScaleOf(options_, poses.length())));
  Candidates out;
  if (windows_ == nullptr) {  // nothing stored: nothing to narrow
    out.ids = *request.passed;
    out.all_passed = true;
    return out;
  }
  std::unordered_set<int64_t> keep;
  if (request.filtered) keep.insert(request.passed->begin(), request.passed->end());
  MOCAPDB_ASSIGN_OR_RETURN(
      const auto hits, windows_->NearestMotions(poses, request.want, [&](int64_t id) {
        return id != request.exclude_id && (!request.filtered || keep.count(id) > 0);
      }));
  for (const auto& [id, distance] : hits) out.ids.push_back(id);
  // The window index leaves out motions shorter than the query: counted as the scan would.
  for (int64_t id : *request.passed) {
    if (windows_->Contains(id) && windows_->Rows(id) < poses.length()) ++out.shorter_left_out;
  }
  return out;
}

}  // namespace mocapdb::search
