// The decoded sequences of a session: see sequence_store.h.
#include "search/sequence_store.h"

#include <algorithm>
#include <string>

#include "engine/parallel.h"
#include "engine/prepared_codec.h"

namespace mocapdb::search {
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

SequenceStore::SequenceStore(Archive archive, int64_t configuration_id, size_t cache_bytes)
    : archive_(std::move(archive)),
      configuration_id_(configuration_id),
      cache_bytes_(cache_bytes) {}

Result<SequenceStore::Decoded> SequenceStore::Decode(const std::vector<int64_t>& ids,
                                                     engine::PreparedParts parts) const {
  std::vector<StoredPreparation> rows;
  if (parts == engine::PreparedParts::kAll) {
    MOCAPDB_ASSIGN_OR_RETURN(rows, archive_.LoadPreparations(configuration_id_, &ids, true));
  } else {
    MOCAPDB_ASSIGN_OR_RETURN(
        rows, archive_.LoadSequencePrefixes(configuration_id_, ids, engine::kPreparedHeadBytes,
                                            [parts](std::string_view head, size_t size) {
                                              return engine::PreparedPrefixBytes(head, size, parts);
                                            }));
  }
  std::vector<Result<engine::Prepared>> decoded(rows.size(), Status::Internal("decode"));
  engine::ParallelFor(rows.size(), 0, [&](size_t i) {
    decoded[i] = engine::DecodePrepared(rows[i].sequences, parts);
  });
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

Status SequenceStore::DecodeChunks(const std::vector<int64_t>& ids,
                                   const std::function<Status(const Decoded&)>& each) const {
  for (size_t b = 0; b < ids.size(); b += kChunk) {
    const std::vector<int64_t> chunk(
        ids.begin() + static_cast<std::ptrdiff_t>(b),
        ids.begin() + static_cast<std::ptrdiff_t>(std::min(ids.size(), b + kChunk)));
    MOCAPDB_ASSIGN_OR_RETURN(const Decoded decoded, Decode(chunk));
    MOCAPDB_RETURN_IF_ERROR(each(decoded));
  }
  return Status::Ok();
}

Status SequenceStore::DecodeEach(
    const std::vector<int64_t>& ids,
    const std::function<Status(int64_t, const engine::Prepared&)>& each) const {
  return DecodeChunks(ids, [&](const Decoded& decoded) {
    for (const auto& [id, prepared] : decoded) MOCAPDB_RETURN_IF_ERROR(each(id, prepared));
    return Status::Ok();
  });
}

Result<engine::FeatureMatrix> SequenceStore::SampleRows(
    const std::vector<int64_t>& ids, int dims,
    const std::function<engine::FeatureMatrix(const engine::Prepared&)>& rows_of) const {
  std::vector<int64_t> sample_ids;
  const size_t every = std::max<size_t>(1, ids.size() / kSampleMotions);
  for (size_t i = 0; i < ids.size(); i += every) sample_ids.push_back(ids[i]);
  std::vector<engine::FeatureMatrix> parts;
  {
    MOCAPDB_ASSIGN_OR_RETURN(const Decoded sample, Decode(sample_ids));
    for (const auto& [id, p] : sample) parts.push_back(rows_of(p));
  }
  Eigen::Index total = 0;
  for (const engine::FeatureMatrix& part : parts) total += part.rows();
  const Eigen::Index stride = std::max<Eigen::Index>(1, (total + kSampleRows - 1) / kSampleRows);
  engine::FeatureMatrix rows((total + stride - 1) / stride, dims);
  Eigen::Index n = 0, seen = 0;
  for (const engine::FeatureMatrix& part : parts) {
    for (Eigen::Index r = 0; r < part.rows(); ++r, ++seen) {
      if (seen % stride == 0 && n < rows.rows()) rows.row(n++) = part.row(r);
    }
  }
  return engine::FeatureMatrix(rows.topRows(n));
}

Result<std::vector<std::shared_ptr<const engine::Prepared>>> SequenceStore::Get(
    const std::vector<int64_t>& ids, engine::PreparedParts parts) {
  const uint64_t tick = ++tick_;
  std::vector<int64_t> load;
  std::unordered_map<int64_t, std::shared_ptr<const engine::Prepared>> loaded;
  // A cached entry serves when it holds what is asked for (a whole motion serves either).
  auto serves = [parts](const Entry& entry) {
    return entry.parts == engine::PreparedParts::kAll || parts == engine::PreparedParts::kFeatures;
  };
  for (int64_t id : ids) {
    auto it = cache_.find(id);
    if (it == cache_.end() || !serves(it->second)) {
      load.push_back(id);
    } else {
      it->second.last_use = tick;
    }
  }
  if (!load.empty()) {
    MOCAPDB_ASSIGN_OR_RETURN(auto decoded, Decode(load, parts));
    for (auto& [id, prepared] : decoded) {
      loaded[id] = std::make_shared<const engine::Prepared>(std::move(prepared));
    }
  }
  std::vector<std::shared_ptr<const engine::Prepared>> out;
  out.reserve(ids.size());
  for (int64_t id : ids) {
    auto fresh = loaded.find(id);
    if (fresh != loaded.end()) {
      out.push_back(fresh->second);
      continue;
    }
    auto hit = cache_.find(id);
    if (hit == cache_.end() || !serves(hit->second)) {
      return Status::Internal(archive_.path().string(),
                              "motion " + std::to_string(id) + " has no prepared row");
    }
    out.push_back(hit->second.prepared);
  }
  // Keep what fits the budget: the new rows, then drop the least recently used. The caller's
  // `out` holds its own references, so dropping entries it uses is safe.
  for (auto& [id, prepared] : loaded) {
    const size_t bytes = PreparedBytes(*prepared);
    Entry& entry = cache_[id];  // a features-only entry is replaced by the whole motion
    cache_total_ = cache_total_ - entry.bytes + bytes;
    entry = Entry{std::move(prepared), bytes, tick, parts};
  }
  if (cache_total_ > cache_bytes_) {
    std::vector<std::pair<uint64_t, int64_t>> by_age;
    by_age.reserve(cache_.size());
    for (const auto& [id, entry] : cache_) by_age.emplace_back(entry.last_use, id);
    std::sort(by_age.begin(), by_age.end());
    for (const auto& [use, id] : by_age) {
      if (cache_total_ <= cache_bytes_) break;
      auto it = cache_.find(id);
      cache_total_ -= it->second.bytes;
      cache_.erase(it);
    }
  }
  return out;
}

const engine::Prepared* SequenceStore::Cached(int64_t id) const {
  const auto it = cache_.find(id);
  return it == cache_.end() || it->second.parts != engine::PreparedParts::kAll
             ? nullptr
             : it->second.prepared.get();
}

void SequenceStore::Clear() {
  cache_.clear();
  cache_total_ = 0;
}

}  // namespace mocapdb::search
