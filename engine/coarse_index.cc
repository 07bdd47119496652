// File: engine/coarse_index.cc
//
// The FLANN coarse index (coarse_index.h). The only file of mocapdb that includes FLANN (house
// rule 2, TOOLCHAIN.md: flann::KDTreeIndex directly, not flann::Index<>, which instantiates every
// index type). FLANN throws; every call into it is wrapped here and turned into a Status.
//
// Storage: a point lives in a "slot". Slot s is FLANN's point id s: FLANN numbers points in
// insertion order, also after removePoint switched it to explicit ids, as long as FLANN never
// rebuilds on its own (we always pass rebuild_threshold 0 to addPoints and rebuild by making a
// new KDTreeIndex). The points of the last build sit in one contiguous block (FLANN's dataset);
// each point added since sits in its own allocation, so no address FLANN holds ever moves.
//
// Byte format (all little-endian):
//   offset       size          field
//   0            8             magic "MCDBCIX1"
//   8            4             version (uint32, 1)
//   12           4             flags (uint32): bit 0 = FLANN trees present
//   16           4             dims (uint32)
//   20           4             trees of the stored forest (uint32; 0 without trees)
//   24           8             slots (uint64): stored points; with trees including dead ones
//   32           8             built_slots (uint64): slots at the last build (growth policy)
//   40           8             tree_bytes (uint64)
//   48           8 slots       ids (int64), by slot
//   ...          slots         live flags (uint8, 0 or 1); all 1 without trees
//   ...          4 slots dims  points (float32), by slot
//   ...          tree_bytes    flann::KDTreeIndex::saveIndex output over exactly these points
//   end - 8      8             checksum (uint64) of every byte before it
#include "engine/coarse_index.h"

#include <flann/algorithms/dist.h>
#include <flann/algorithms/kdtree_index.h>
#include <flann/util/saving.h>
#include <stdio.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <unordered_map>

#include "engine/internal/checksum.h"
#include "engine/internal/little_endian.h"

namespace mocapdb::engine {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the coarse index byte format is little-endian");

using Forest = flann::KDTreeIndex<flann::L2<float>>;

constexpr std::string_view kPlace = "coarse index";
constexpr char kMagic[8] = {'M', 'C', 'D', 'B', 'C', 'I', 'X', '1'};
constexpr uint32_t kVersion = 1;
constexpr uint32_t kFlagTrees = 1;
constexpr size_t kHeaderBytes = 48;
constexpr size_t kChecksumBytes = 8;
constexpr uint32_t kMaxDims = 1u << 20;
constexpr int kMaxTrees = 64;
constexpr double kMaxRebuildFactor = 1000;
// KnnFiltered scans every point once the widened k reaches size / kScanFraction.
constexpr int64_t kScanFraction = 8;
constexpr int kWidenFactor = 4;

// --- hashing: integrity checksum (internal/checksum.h) and the order-independent fingerprint ---
using internal::Checksum;
using internal::Mix;

// Hash of one (id, point) pair; the fingerprint is the wrapping sum over pairs, so it does not
// depend on their order and Add/Remove update it in O(d). -0 counts as +0.
uint64_t PairHash(int64_t id, const float* p, int d) {
  uint64_t h = Mix(static_cast<uint64_t>(id) ^ 0x243f6a8885a308d3ULL);
  for (int j = 0; j < d; ++j) {
    const float v = p[j] == 0.0f ? 0.0f : p[j];
    h = Mix(h ^ (std::bit_cast<uint32_t>(v) + (static_cast<uint64_t>(j) << 32)));
  }
  return h;
}

uint64_t FinishFingerprint(uint64_t sum, size_t count, int dims) {
  return Mix(sum ^ Mix(count * 0x9e3779b97f4a7c15ULL + static_cast<uint64_t>(dims)));
}

// --- little-endian byte helpers ---

using internal::Get;
using internal::Put;

// memcpy that allows empty vectors (whose data() may be null).
void CopyBytes(void* dst, const char* src, size_t bytes) {
  if (bytes > 0) std::memcpy(dst, src, bytes);
}

// FLANN searches only the first tree when exact (and complains on stderr about the others).
int ForestTrees(const CoarseIndexOptions& options) {
  return options.checks == kExactChecks ? 1 : options.trees;
}

float SquaredDistance(const float* a, const float* b, int d) {
  float s = 0;
  for (int j = 0; j < d; ++j) {
    const float t = a[j] - b[j];
    s += t * t;
  }
  return s;
}

void SortByDistanceThenId(std::vector<std::pair<int64_t, float>>* r) {
  std::sort(r->begin(), r->end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second < b.second : a.first < b.first;
  });
}

}  // namespace

struct CoarseIndex::State {
  CoarseIndexOptions options;
  int dims = 0;
  std::vector<float> base;                      // built_slots x dims, FLANN's dataset
  std::vector<std::unique_ptr<float[]>> extra;  // points added since the last build
  std::vector<const float*> slot_point;
  std::vector<int64_t> slot_id;
  std::vector<uint8_t> slot_live;
  std::unordered_map<int64_t, size_t> slot_of;  // live ids only
  size_t built_slots = 0;
  size_t dead = 0;
  uint64_t fingerprint_sum = 0;
  std::unique_ptr<Forest> forest;  // null exactly when there are no slots

  size_t live() const { return slot_of.size(); }

  // Makes a new forest over the live points, in slot order, and drops the dead ones.
  Status Rebuild() {
    std::vector<float> new_base;
    std::vector<int64_t> new_ids;
    new_base.reserve(live() * static_cast<size_t>(dims));
    new_ids.reserve(live());
    for (size_t s = 0; s < slot_id.size(); ++s) {
      if (!slot_live[s]) continue;
      new_base.insert(new_base.end(), slot_point[s], slot_point[s] + dims);
      new_ids.push_back(slot_id[s]);
    }
    std::unique_ptr<Forest> new_forest;
    if (!new_ids.empty()) {
      try {
        std::srand(options.seed);
        flann::Matrix<float> data(new_base.data(), new_ids.size(), static_cast<size_t>(dims));
        new_forest = std::make_unique<Forest>(data, flann::KDTreeIndexParams(ForestTrees(options)));
        new_forest->buildIndex();
      } catch (const std::exception& e) {
        return Status::Internal(kPlace, std::string("FLANN build failed: ") + e.what());
      }
    }
    Adopt(std::move(new_base), std::move(new_ids), std::vector<uint8_t>(), std::move(new_forest));
    return Status::Ok();
  }

  // Replaces the storage by `points` (ids.size() x dims) and `forest` built or loaded over it;
  // `live_flags` empty means all live. The fingerprint is unchanged for a rebuild and recomputed
  // by the caller otherwise.
  void Adopt(std::vector<float> points, std::vector<int64_t> ids, std::vector<uint8_t> live_flags,
             std::unique_ptr<Forest> new_forest) {
    forest = std::move(new_forest);
    base = std::move(points);
    extra.clear();
    const size_t n = ids.size();
    slot_id = std::move(ids);
    slot_live = live_flags.empty() ? std::vector<uint8_t>(n, 1) : std::move(live_flags);
    slot_point.resize(n);
    slot_of.clear();
    slot_of.reserve(n);
    dead = 0;
    for (size_t s = 0; s < n; ++s) {
      slot_point[s] = base.data() + s * static_cast<size_t>(dims);
      if (slot_live[s]) {
        slot_of.emplace(slot_id[s], s);
      } else {
        ++dead;
      }
    }
    built_slots = n;
    if (n == 0) forest.reset();
  }

  uint64_t RecomputeFingerprintSum() const {
    uint64_t sum = 0;
    for (const auto& [id, s] : slot_of) sum += PairHash(id, slot_point[s], dims);
    return sum;
  }

  std::vector<std::pair<int64_t, float>> Search(const float* query, size_t k) const {
    std::vector<std::pair<int64_t, float>> out;
    if (forest == nullptr || k == 0) return out;
    std::vector<std::vector<size_t>> indices;
    std::vector<std::vector<float>> dists;
    flann::Matrix<float> q(const_cast<float*>(query), 1, static_cast<size_t>(dims));
    flann::SearchParams params(options.checks == kExactChecks ? flann::FLANN_CHECKS_UNLIMITED
                                                              : options.checks);
    params.cores = 1;
    params.sorted = true;
    try {
      forest->knnSearch(q, indices, dists, k, params);
    } catch (const std::exception&) {
      return out;  // FLANN throws only on misuse, which the checks above rule out
    }
    out.reserve(indices[0].size());
    for (size_t i = 0; i < indices[0].size(); ++i) {
      const size_t s = indices[0][i];
      if (s >= slot_id.size() || !slot_live[s]) continue;
      out.emplace_back(slot_id[s], std::sqrt(std::max(0.0f, dists[0][i])));
    }
    SortByDistanceThenId(&out);
    return out;
  }

  std::vector<std::pair<int64_t, float>> Scan(const float* query, size_t k,
                                              const std::function<bool(int64_t)>& keep) const {
    std::vector<std::pair<int64_t, float>> all;
    for (size_t s = 0; s < slot_id.size(); ++s) {
      if (!slot_live[s] || !keep(slot_id[s])) continue;
      all.emplace_back(slot_id[s], std::sqrt(SquaredDistance(query, slot_point[s], dims)));
    }
    const size_t n = std::min(k, all.size());
    std::partial_sort(all.begin(), all.begin() + static_cast<std::ptrdiff_t>(n), all.end(),
                      [](const auto& a, const auto& b) {
                        return a.second != b.second ? a.second < b.second : a.first < b.first;
                      });
    all.resize(n);
    return all;
  }
};

Status ValidateCoarseIndexOptions(const CoarseIndexOptions& options) {
  if (options.trees < 1 || options.trees > kMaxTrees) {
    return Status::InvalidArgument("coarse index options",
                                   "trees must be in 1..64, got " + std::to_string(options.trees));
  }
  if (options.checks != kExactChecks && options.checks < 1) {
    return Status::InvalidArgument(
        "coarse index options",
        "checks must be >= 1 or -1 (exact), got " + std::to_string(options.checks));
  }
  if (!(options.rebuild_factor > 1 && options.rebuild_factor <= kMaxRebuildFactor)) {
    return Status::InvalidArgument(
        "coarse index options",
        "rebuild_factor must be in (1, 1000], got " + std::to_string(options.rebuild_factor));
  }
  return Status::Ok();
}

CoarseIndex::CoarseIndex(std::unique_ptr<State> state) : state_(std::move(state)) {}
CoarseIndex::CoarseIndex(CoarseIndex&& other) noexcept = default;
CoarseIndex& CoarseIndex::operator=(CoarseIndex&& other) noexcept = default;
CoarseIndex::~CoarseIndex() = default;

Result<CoarseIndex> CoarseIndex::Build(std::vector<int64_t> ids, Eigen::MatrixXf points,
                                       const CoarseIndexOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidateCoarseIndexOptions(options));
  const size_t n = ids.size();
  if (static_cast<Eigen::Index>(n) != points.rows()) {
    return Status::InvalidArgument(
        kPlace, std::to_string(n) + " ids for " + std::to_string(points.rows()) + " points");
  }
  if (points.cols() > static_cast<Eigen::Index>(kMaxDims)) {
    return Status::InvalidArgument(
        kPlace, "vectors of " + std::to_string(points.cols()) + " values exceed the limit of 2^20");
  }
  const int d = static_cast<int>(points.cols());
  if (n > 0 && d == 0) return Status::InvalidArgument(kPlace, "vectors of 0 values");
  auto state = std::make_unique<State>();
  state->options = options;
  state->dims = d;
  std::vector<float> rows(n * static_cast<size_t>(d));
  Eigen::Map<Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
      rows.data(), static_cast<Eigen::Index>(n), d) = points;
  std::unordered_map<int64_t, size_t> seen;
  seen.reserve(n);
  for (size_t i = 0; i < n; ++i) {
    if (!seen.emplace(ids[i], i).second) {
      return Status::InvalidArgument(kPlace, "duplicate id " + std::to_string(ids[i]));
    }
    if (!points.row(static_cast<Eigen::Index>(i)).allFinite()) {
      return Status::InvalidArgument(
          kPlace, "non-finite value in the vector of id " + std::to_string(ids[i]));
    }
  }
  state->Adopt(std::move(rows), std::move(ids), {}, nullptr);
  state->fingerprint_sum = state->RecomputeFingerprintSum();
  MOCAPDB_RETURN_IF_ERROR(state->Rebuild());
  return CoarseIndex(std::move(state));
}

Status CoarseIndex::Add(int64_t id, const Eigen::Ref<const Eigen::VectorXf>& point) {
  State& st = *state_;
  int dims = st.dims;
  if (dims == 0 && st.slot_id.empty()) {
    if (point.size() == 0 || point.size() > static_cast<Eigen::Index>(kMaxDims)) {
      return Status::InvalidArgument(
          kPlace, "vector of " + std::to_string(point.size()) + " values for an empty index");
    }
    dims = static_cast<int>(point.size());
  }
  if (point.size() != dims) {
    return Status::InvalidArgument(kPlace, "vector of " + std::to_string(point.size()) +
                                               " values for an index of " + std::to_string(dims));
  }
  if (!point.allFinite()) {
    return Status::InvalidArgument(kPlace,
                                   "non-finite value in the vector of id " + std::to_string(id));
  }
  if (st.slot_of.count(id) != 0) {
    return Status::InvalidArgument(kPlace, "id " + std::to_string(id) + " already present");
  }
  st.dims = dims;
  auto copy = std::make_unique<float[]>(static_cast<size_t>(st.dims));
  std::copy(point.data(), point.data() + st.dims, copy.get());
  const size_t s = st.slot_id.size();
  st.slot_point.push_back(copy.get());
  st.slot_id.push_back(id);
  st.slot_live.push_back(1);
  st.slot_of.emplace(id, s);
  st.extra.push_back(std::move(copy));
  st.fingerprint_sum += PairHash(id, st.slot_point[s], st.dims);
  const bool grow =
      st.forest == nullptr || static_cast<double>(st.slot_id.size()) >
                                  st.options.rebuild_factor * static_cast<double>(st.built_slots);
  if (grow) return st.Rebuild();
  try {
    flann::Matrix<float> row(st.extra.back().get(), 1, static_cast<size_t>(st.dims));
    st.forest->addPoints(row, /*rebuild_threshold=*/0);
  } catch (const std::exception& e) {
    return Status::Internal(kPlace, std::string("FLANN addPoints failed: ") + e.what());
  }
  return Status::Ok();
}

Status CoarseIndex::Remove(int64_t id) {
  State& st = *state_;
  auto it = st.slot_of.find(id);
  if (it == st.slot_of.end()) {
    return Status::NotFound(kPlace, "id " + std::to_string(id) + " not present");
  }
  const size_t s = it->second;
  st.slot_of.erase(it);
  st.slot_live[s] = 0;
  ++st.dead;
  st.fingerprint_sum -= PairHash(id, st.slot_point[s], st.dims);
  st.forest->removePoint(s);  // marks a bit; does not throw
  if (st.dead > st.live()) {
    // Compaction only restores search speed and recall; the point is already invisible, so a
    // failed rebuild (out of memory) leaves a correct index and is not reported.
    (void)st.Rebuild();
  }
  return Status::Ok();
}

std::vector<std::pair<int64_t, float>> CoarseIndex::Knn(
    const Eigen::Ref<const Eigen::VectorXf>& query, int k) const {
  const State& st = *state_;
  if (k <= 0 || st.live() == 0) return {};
  MOCAPDB_DCHECK(query.size() == st.dims, "CoarseIndex::Knn: query length != dims()");
  if (!query.allFinite()) return {};
  return st.Search(query.data(), std::min(static_cast<size_t>(k), st.live()));
}

std::vector<std::pair<int64_t, float>> CoarseIndex::KnnFiltered(
    const Eigen::Ref<const Eigen::VectorXf>& query, int k,
    const std::function<bool(int64_t)>& keep) const {
  const State& st = *state_;
  if (k <= 0 || st.live() == 0) return {};
  MOCAPDB_DCHECK(query.size() == st.dims, "CoarseIndex::KnnFiltered: query length != dims()");
  if (!query.allFinite()) return {};
  const size_t live = st.live();
  const size_t want = static_cast<size_t>(k);
  for (size_t ask = std::min(want, live);; ask = std::min(live, ask * kWidenFactor)) {
    if (static_cast<int64_t>(ask) * kScanFraction >= static_cast<int64_t>(live)) {
      return st.Scan(query.data(), want, keep);
    }
    std::vector<std::pair<int64_t, float>> found = st.Search(query.data(), ask);
    std::erase_if(found, [&keep](const auto& p) { return !keep(p.first); });
    if (found.size() >= want || ask >= live) {
      if (found.size() > want) found.resize(want);
      return found;
    }
  }
}

int CoarseIndex::size() const { return static_cast<int>(state_->live()); }
int CoarseIndex::dims() const { return state_->dims; }
bool CoarseIndex::Contains(int64_t id) const { return state_->slot_of.count(id) != 0; }

uint64_t CoarseIndex::Fingerprint() const {
  return FinishFingerprint(state_->fingerprint_sum, state_->live(), state_->dims);
}

uint64_t CoarseIndex::FingerprintOf(const std::vector<int64_t>& ids,
                                    const Eigen::MatrixXf& points) {
  MOCAPDB_DCHECK(static_cast<Eigen::Index>(ids.size()) == points.rows(),
                 "CoarseIndex::FingerprintOf: ids.size() != points.rows()");
  const int d = static_cast<int>(points.cols());
  std::vector<float> row(static_cast<size_t>(d));
  uint64_t sum = 0;
  for (size_t i = 0; i < ids.size(); ++i) {
    for (int j = 0; j < d; ++j) row[j] = points(static_cast<Eigen::Index>(i), j);
    sum += PairHash(ids[i], row.data(), d);
  }
  return FinishFingerprint(sum, ids.size(), d);
}

std::string CoarseIndex::Serialize() const {
  const State& st = *state_;
  std::string tree;
  if (st.options.serialize_trees && st.forest != nullptr) {
    char* buffer = nullptr;
    size_t length = 0;
    FILE* stream = open_memstream(&buffer, &length);
    bool ok = stream != nullptr;
    if (ok) {
      try {
        st.forest->saveIndex(stream);
      } catch (const std::exception&) {
        ok = false;
      }
      ok = (std::fclose(stream) == 0) && ok;
    }
    if (ok) tree.assign(buffer, length);
    std::free(buffer);
    // On failure (out of memory) the trees are left out; Deserialize then rebuilds.
  }
  const bool with_trees = !tree.empty();
  // Without trees only live points are stored; with them every slot, as FLANN numbers them.
  std::vector<size_t> slots;
  slots.reserve(st.slot_id.size());
  for (size_t s = 0; s < st.slot_id.size(); ++s) {
    if (with_trees || st.slot_live[s]) slots.push_back(s);
  }
  std::string out(kMagic, sizeof(kMagic));
  out.reserve(kHeaderBytes + slots.size() * (9 + 4 * static_cast<size_t>(st.dims)) + tree.size() +
              kChecksumBytes);
  Put<uint32_t>(&out, kVersion);
  Put<uint32_t>(&out, with_trees ? kFlagTrees : 0);
  Put<uint32_t>(&out, static_cast<uint32_t>(st.dims));
  Put<uint32_t>(&out, with_trees ? static_cast<uint32_t>(ForestTrees(st.options)) : 0);
  Put<uint64_t>(&out, slots.size());
  Put<uint64_t>(&out, with_trees ? st.built_slots : slots.size());
  Put<uint64_t>(&out, tree.size());
  for (size_t s : slots) Put<int64_t>(&out, st.slot_id[s]);
  for (size_t s : slots) Put<uint8_t>(&out, st.slot_live[s]);
  for (size_t s : slots) {
    out.append(reinterpret_cast<const char*>(st.slot_point[s]),
               sizeof(float) * static_cast<size_t>(st.dims));
  }
  out += tree;
  Put<uint64_t>(&out, Checksum(out));
  return out;
}

Result<CoarseIndex> CoarseIndex::Deserialize(std::string_view bytes,
                                             const CoarseIndexOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidateCoarseIndexOptions(options));
  if (bytes.size() < kHeaderBytes + kChecksumBytes) {
    return Status::Corruption(kPlace, "truncated: " + std::to_string(bytes.size()) + " bytes");
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) {
    return Status::Corruption(kPlace, "bad magic");
  }
  const char* p = bytes.data();
  const uint32_t version = Get<uint32_t>(p + 8);
  if (version != kVersion) {
    return Status::Corruption(kPlace, "unsupported version " + std::to_string(version));
  }
  const uint32_t flags = Get<uint32_t>(p + 12);
  const uint32_t dims = Get<uint32_t>(p + 16);
  const uint32_t stored_trees = Get<uint32_t>(p + 20);
  const uint64_t slots = Get<uint64_t>(p + 24);
  const uint64_t built_slots = Get<uint64_t>(p + 32);
  const uint64_t tree_bytes = Get<uint64_t>(p + 40);
  const bool with_trees = (flags & kFlagTrees) != 0;
  if ((flags & ~kFlagTrees) != 0 || dims > kMaxDims || (slots > 0 && dims == 0) ||
      built_slots > slots || with_trees != (tree_bytes > 0) ||
      (with_trees && (stored_trees < 1 || stored_trees > kMaxTrees))) {
    return Status::Corruption(kPlace, "inconsistent header");
  }
  // Every count is bounded by the byte length before any multiplication can overflow.
  const uint64_t limit = bytes.size();
  const uint64_t per_slot = 9 + 4 * static_cast<uint64_t>(dims);
  if (slots > limit / per_slot || tree_bytes > limit) {
    return Status::Corruption(
        kPlace, "length " + std::to_string(bytes.size()) + " too short for the header's counts");
  }
  const uint64_t expected = kHeaderBytes + slots * per_slot + tree_bytes + kChecksumBytes;
  if (expected != limit) {
    return Status::Corruption(kPlace, "length " + std::to_string(bytes.size()) + " != expected " +
                                          std::to_string(expected));
  }
  if (Get<uint64_t>(p + expected - kChecksumBytes) !=
      Checksum(bytes.substr(0, expected - kChecksumBytes))) {
    return Status::Corruption(kPlace, "checksum mismatch");
  }
  const size_t n = slots;
  const size_t d = dims;
  std::vector<int64_t> ids(n);
  std::vector<uint8_t> live(n);
  std::vector<float> points(n * d);
  const char* q = p + kHeaderBytes;
  CopyBytes(ids.data(), q, 8 * n);
  q += 8 * n;
  CopyBytes(live.data(), q, n);
  q += n;
  CopyBytes(points.data(), q, 4 * n * d);
  q += 4 * n * d;
  const std::string_view tree(q, tree_bytes);
  std::unordered_map<int64_t, size_t> seen;
  seen.reserve(n);
  for (size_t s = 0; s < n; ++s) {
    if (live[s] > 1 || (!with_trees && live[s] == 0)) {
      return Status::Corruption(kPlace, "bad live flag at slot " + std::to_string(s));
    }
    if (!live[s]) continue;
    if (!seen.emplace(ids[s], s).second) {
      return Status::Corruption(kPlace, "duplicate id " + std::to_string(ids[s]));
    }
    for (size_t j = 0; j < d; ++j) {
      if (!std::isfinite(points[s * d + j])) {
        return Status::Corruption(kPlace, "non-finite value for id " + std::to_string(ids[s]));
      }
    }
  }

  auto state = std::make_unique<State>();
  state->options = options;
  state->dims = static_cast<int>(dims);
  if (!with_trees || static_cast<int>(stored_trees) != ForestTrees(options) || seen.empty()) {
    state->Adopt(std::move(points), std::move(ids), std::move(live), nullptr);
    state->fingerprint_sum = state->RecomputeFingerprintSum();
    MOCAPDB_RETURN_IF_ERROR(state->Rebuild());
    return CoarseIndex(std::move(state));
  }

  // FLANN's own header must describe exactly these points before FLANN reads a byte of it.
  flann::IndexHeaderStruct header;
  if (tree.size() < sizeof(header)) return Status::Corruption(kPlace, "FLANN data truncated");
  std::memcpy(&header, tree.data(), sizeof(header));
  const std::string_view signature(header.signature,
                                   strnlen(header.signature, sizeof(header.signature)));
  if (signature.substr(0, 12) != "FLANN_INDEX_" || header.data_type != flann::FLANN_FLOAT32 ||
      header.index_type != flann::FLANN_INDEX_KDTREE || header.rows != n || header.cols != d ||
      header.compression != 1 || header.first_block_size > tree.size()) {
    return Status::Corruption(kPlace, "FLANN header does not match the stored points");
  }
  std::unique_ptr<Forest> forest;
  try {
    flann::Matrix<float> data(points.data(), n, d);
    forest = std::make_unique<Forest>(data, flann::KDTreeIndexParams(ForestTrees(options)));
    FILE* stream = fmemopen(const_cast<char*>(tree.data()), tree.size(), "rb");
    if (stream == nullptr) return Status::Internal(kPlace, "fmemopen failed");
    try {
      forest->loadIndex(stream);
    } catch (...) {
      std::fclose(stream);
      throw;
    }
    std::fclose(stream);
  } catch (const std::exception& e) {
    return Status::Corruption(kPlace, std::string("FLANN load failed: ") + e.what());
  }
  if (forest->size() != seen.size() || forest->veclen() != d) {
    return Status::Corruption(kPlace, "FLANN trees hold " + std::to_string(forest->size()) +
                                          " live points, the header " +
                                          std::to_string(seen.size()));
  }
  state->Adopt(std::move(points), std::move(ids), std::move(live), std::move(forest));
  state->built_slots = built_slots;
  state->fingerprint_sum = state->RecomputeFingerprintSum();
  return CoarseIndex(std::move(state));
}

}  // namespace mocapdb::engine
