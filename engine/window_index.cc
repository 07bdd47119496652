// File: engine/window_index.cc
//
// The window index of partial queries (window_index.h).
//
// Byte format of part 0, the header (all little-endian):
//   offset  size          field
//   0       8             magic "MCDBWIX1"
//   8       4             version (uint32, 1)
//   12      4             min_window (uint32)
//   16      4             scales (uint32)
//   20      4             segments (uint32)
//   24      4             pose dims (uint32)
//   28      4             reserved (0)
//   32      8             pca_bytes (uint64)
//   40      8             motions (uint64)
//   48      pca_bytes     EncodePca of the row projection
//   ...     24 motions    per motion, ascending id: id (int64), rows (int32), 0 (uint32), hash
//   end - 8 8             checksum (uint64) of every byte before it
// Part 1 + s: CoarseIndex::Serialize bytes of scale s (checksummed by that format).
#include "engine/window_index.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <map>
#include <unordered_map>

#include "engine/internal/checksum.h"
#include "engine/internal/little_endian.h"
#include "engine/pca.h"

namespace mocapdb::engine {
namespace {

static_assert(std::endian::native == std::endian::little,
              "the window index byte format is little-endian");

constexpr std::string_view kPlace = "window index";
constexpr char kMagic[8] = {'M', 'C', 'D', 'B', 'W', 'I', 'X', '1'};
constexpr uint32_t kVersion = 1;
constexpr size_t kHeaderBytes = 48;
constexpr size_t kMotionBytes = 24;
constexpr size_t kChecksumBytes = 8;
constexpr int kMaxScales = 12;
constexpr int64_t kMaxMotionId = int64_t{1} << 43;
// Window hits asked per piece, per wanted motion (adjacent windows of one motion crowd the
// nearest hits), and the widening factor when too few distinct motions came back.
constexpr int kHitsPerMotion = 4;
constexpr int kWidenFactor = 4;

using internal::Get;
using internal::Put;

uint64_t PairHash(int64_t id, uint64_t hash) {
  return internal::Mix(static_cast<uint64_t>(id) * 0x9e3779b97f4a7c15ULL ^ internal::Mix(hash));
}

uint64_t FinishFingerprint(uint64_t sum, size_t count) {
  return internal::Mix(sum ^ internal::Mix(count + 0x243f6a8885a308d3ULL));
}

// Prefix sums over time of the projected rows: (n + 1) x c, in double so that window means of
// long motions keep float precision.
Eigen::MatrixXd ProjectedPrefix(const PcaModel& pca, const FeatureMatrix& rows) {
  const Eigen::MatrixXf projected =
      (rows.rowwise() - pca.mean.transpose()) * pca.components.transpose();
  Eigen::MatrixXd prefix(projected.rows() + 1, projected.cols());
  prefix.row(0).setZero();
  for (Eigen::Index i = 0; i < projected.rows(); ++i) {
    prefix.row(i + 1) = prefix.row(i) + projected.row(i).cast<double>();
  }
  return prefix;
}

// The PAA of projected rows [start, start + window) as `segments` x c values.
void WindowVector(const Eigen::MatrixXd& prefix, int start, int window, int segments, float* out) {
  const int part = window / segments;
  const Eigen::Index c = prefix.cols();
  for (int s = 0; s < segments; ++s) {
    const int a = start + s * part;
    for (Eigen::Index j = 0; j < c; ++j) {
      out[s * c + j] = static_cast<float>((prefix(a + part, j) - prefix(a, j)) / part);
    }
  }
}

Status CheckRows(const FeatureSequence& poses, int dims, std::string_view what) {
  if (poses.dims() != dims) {
    return Status::InvalidArgument(kPlace, std::string(what) + " has rows of " +
                                               std::to_string(poses.dims()) +
                                               " values, the index holds " + std::to_string(dims));
  }
  if (!poses.features.allFinite()) {
    return Status::InvalidArgument(kPlace, std::string(what) + " has a value that is not finite");
  }
  return Status::Ok();
}

}  // namespace

int64_t WindowCount(int rows, int window) {
  if (window <= 0 || rows < window) return 0;
  const int stride = std::max(1, window / 2);
  const int64_t last = rows - window;
  return last / stride + 1 + (last % stride != 0 ? 1 : 0);
}

int WindowStart(int rows, int window, int64_t ordinal) {
  const int stride = std::max(1, window / 2);
  return static_cast<int>(std::min<int64_t>(ordinal * stride, rows - window));
}

Status ValidateWindowIndexOptions(const WindowIndexOptions& o) {
  auto bad = [](const std::string& what) {
    return Status::InvalidArgument("window index options", what);
  };
  if (o.segments < 1) return bad("segments must be >= 1, got " + std::to_string(o.segments));
  if (o.min_window < o.segments || o.min_window % o.segments != 0) {
    return bad("min_window must be a multiple of segments (" + std::to_string(o.segments) +
               "), got " + std::to_string(o.min_window));
  }
  if (o.scales < 1 || o.scales > kMaxScales) {
    return bad("scales must be in 1.." + std::to_string(kMaxScales) + ", got " +
               std::to_string(o.scales));
  }
  if (int64_t{o.min_window} << (o.scales - 1) > (int64_t{1} << 24)) {
    return bad("the longest window exceeds 2^24 rows");
  }
  if (o.components < 1) {
    return bad("components must be >= 1, got " + std::to_string(o.components));
  }
  return ValidateCoarseIndexOptions(o.index);
}

struct WindowIndex::State {
  WindowIndexOptions options;
  PcaModel pca;
  int dims = 0;
  struct Entry {
    int rows = 0;
    uint64_t hash = 0;
  };
  std::map<int64_t, Entry> motions;
  std::vector<std::unique_ptr<CoarseIndex>> scales;  // one per window length; null: not loaded
  uint64_t fingerprint_sum = 0;

  int window(int s) const { return options.min_window << s; }
  Status CheckAllLoaded() const {
    for (size_t s = 0; s < scales.size(); ++s) {
      if (scales[s] == nullptr) {
        return Status::InvalidArgument(kPlace, "scale " + std::to_string(s) + " is not loaded");
      }
    }
    return Status::Ok();
  }
  int vector_length() const { return options.segments * pca.output_dims(); }

  // Windows of `poses` at every scale, appended to (ids, values) per scale.
  Status Windows(int64_t motion_id, const FeatureSequence& poses,
                 std::vector<std::vector<int64_t>>* ids,
                 std::vector<std::vector<float>>* values) const {
    MOCAPDB_RETURN_IF_ERROR(CheckRows(poses, dims, "motion " + std::to_string(motion_id)));
    if (motion_id < 0 || motion_id >= kMaxMotionId) {
      return Status::InvalidArgument(
          kPlace, "motion id " + std::to_string(motion_id) + " is outside 0..2^43-1");
    }
    const int rows = poses.length();
    if (WindowCount(rows, window(0)) > kWindowsPerMotion) {
      return Status::InvalidArgument(kPlace, "motion " + std::to_string(motion_id) + " has " +
                                                 std::to_string(rows) + " rows: more than " +
                                                 std::to_string(kWindowsPerMotion) +
                                                 " windows of " + std::to_string(window(0)));
    }
    if (rows < window(0)) return Status::Ok();
    const Eigen::MatrixXd prefix = ProjectedPrefix(pca, poses.features);
    const int length = vector_length();
    for (int s = 0; s < options.scales; ++s) {
      const int w = window(s);
      const int64_t count = WindowCount(rows, w);
      auto& out = (*values)[s];
      for (int64_t j = 0; j < count; ++j) {
        (*ids)[s].push_back(motion_id * kWindowsPerMotion + j);
        out.resize(out.size() + static_cast<size_t>(length));
        WindowVector(prefix, WindowStart(rows, w, j), w, options.segments,
                     out.data() + out.size() - static_cast<size_t>(length));
      }
    }
    return Status::Ok();
  }

  void List(int64_t motion_id, int rows, uint64_t hash) {
    motions[motion_id] = Entry{rows, hash};
    fingerprint_sum += PairHash(motion_id, hash);
  }
};

WindowIndex::WindowIndex(std::unique_ptr<State> state) : state_(std::move(state)) {}
WindowIndex::WindowIndex(WindowIndex&& other) noexcept = default;
WindowIndex& WindowIndex::operator=(WindowIndex&& other) noexcept = default;
WindowIndex::~WindowIndex() = default;

Result<WindowIndex> WindowIndex::Create(const Eigen::Ref<const Eigen::MatrixXf>& sample_rows,
                                        const WindowIndexOptions& options) {
  MOCAPDB_RETURN_IF_ERROR(ValidateWindowIndexOptions(options));
  if (sample_rows.rows() < 1 || sample_rows.cols() < 1) {
    return Status::InvalidArgument(kPlace, "the PCA sample is empty");
  }
  if (!sample_rows.allFinite()) {
    return Status::InvalidArgument(kPlace, "the PCA sample has a value that is not finite");
  }
  auto state = std::make_unique<State>();
  state->options = options;
  state->dims = static_cast<int>(sample_rows.cols());
  const int k = static_cast<int>(
      std::min<Eigen::Index>({options.components, sample_rows.rows(), sample_rows.cols()}));
  state->pca = FitPca(sample_rows, k);
  state->options.components = k;
  for (int s = 0; s < options.scales; ++s) {
    MOCAPDB_ASSIGN_OR_RETURN(
        CoarseIndex index,
        CoarseIndex::Build({}, Eigen::MatrixXf(0, state->vector_length()), options.index));
    state->scales.push_back(std::make_unique<CoarseIndex>(std::move(index)));
  }
  return WindowIndex(std::move(state));
}

Result<WindowIndex> WindowIndex::Build(const Eigen::Ref<const Eigen::MatrixXf>& sample_rows,
                                       const WindowIndexOptions& options,
                                       const std::function<Status(const MotionSink&)>& for_each) {
  MOCAPDB_ASSIGN_OR_RETURN(WindowIndex index, Create(sample_rows, options));
  State& st = *index.state_;
  std::vector<std::vector<int64_t>> ids(static_cast<size_t>(options.scales));
  std::vector<std::vector<float>> values(static_cast<size_t>(options.scales));
  MOCAPDB_RETURN_IF_ERROR(for_each([&](int64_t id, uint64_t hash, const FeatureSequence& poses) {
    if (st.motions.count(id) > 0) {
      return Status::InvalidArgument(kPlace, "motion " + std::to_string(id) + " given twice");
    }
    MOCAPDB_RETURN_IF_ERROR(st.Windows(id, poses, &ids, &values));
    st.List(id, poses.length(), hash);
    return Status::Ok();
  }));
  const int length = st.vector_length();
  for (int s = 0; s < options.scales; ++s) {
    const auto n = static_cast<Eigen::Index>(ids[s].size());
    Eigen::MatrixXf points =
        Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>>(
            values[s].data(), n, length);
    std::vector<float>().swap(values[s]);
    MOCAPDB_ASSIGN_OR_RETURN(
        CoarseIndex built, CoarseIndex::Build(std::move(ids[s]), std::move(points), options.index));
    st.scales[s] = std::make_unique<CoarseIndex>(std::move(built));
  }
  return index;
}

Status WindowIndex::Add(int64_t motion_id, uint64_t content_hash, const FeatureSequence& poses) {
  State& st = *state_;
  MOCAPDB_RETURN_IF_ERROR(st.CheckAllLoaded());
  if (st.motions.count(motion_id) > 0) {
    return Status::InvalidArgument(kPlace,
                                   "motion " + std::to_string(motion_id) + " is already indexed");
  }
  std::vector<std::vector<int64_t>> ids(st.scales.size());
  std::vector<std::vector<float>> values(st.scales.size());
  MOCAPDB_RETURN_IF_ERROR(st.Windows(motion_id, poses, &ids, &values));
  const int length = st.vector_length();
  for (size_t s = 0; s < st.scales.size(); ++s) {
    for (size_t j = 0; j < ids[s].size(); ++j) {
      Status added = st.scales[s]->Add(
          ids[s][j], Eigen::Map<const Eigen::VectorXf>(values[s].data() + j * length, length));
      if (!added.ok()) {
        // Roll back this motion's windows so the index stays consistent.
        for (size_t r = 0; r <= s; ++r) {
          for (size_t i = 0; i < (r < s ? ids[r].size() : j); ++i) {
            (void)st.scales[r]->Remove(ids[r][i]);
          }
        }
        return added;
      }
    }
  }
  st.List(motion_id, poses.length(), content_hash);
  return Status::Ok();
}

Status WindowIndex::Remove(int64_t motion_id) {
  State& st = *state_;
  MOCAPDB_RETURN_IF_ERROR(st.CheckAllLoaded());
  auto it = st.motions.find(motion_id);
  if (it == st.motions.end()) {
    return Status::NotFound(kPlace, "motion " + std::to_string(motion_id) + " is not indexed");
  }
  for (int s = 0; s < static_cast<int>(st.scales.size()); ++s) {
    const int64_t count = WindowCount(it->second.rows, st.window(s));
    for (int64_t j = 0; j < count; ++j) {
      MOCAPDB_RETURN_IF_ERROR(st.scales[s]->Remove(motion_id * kWindowsPerMotion + j));
    }
  }
  st.fingerprint_sum -= PairHash(motion_id, it->second.hash);
  st.motions.erase(it);
  return Status::Ok();
}

bool WindowIndex::Contains(int64_t motion_id) const { return state_->motions.count(motion_id) > 0; }

uint64_t WindowIndex::ContentHash(int64_t motion_id) const {
  return state_->motions.at(motion_id).hash;
}

int WindowIndex::Rows(int64_t motion_id) const { return state_->motions.at(motion_id).rows; }

std::vector<int64_t> WindowIndex::MotionIds() const {
  std::vector<int64_t> out;
  out.reserve(state_->motions.size());
  for (const auto& [id, entry] : state_->motions) out.push_back(id);
  return out;
}

int WindowIndex::motions() const { return static_cast<int>(state_->motions.size()); }

int64_t WindowIndex::windows() const {
  int64_t n = 0;
  for (const auto& s : state_->scales) n += s != nullptr ? s->size() : 0;
  return n;
}

int WindowIndex::pose_dims() const { return state_->dims; }
const WindowIndexOptions& WindowIndex::options() const { return state_->options; }

uint64_t WindowIndex::Fingerprint() const {
  return FinishFingerprint(state_->fingerprint_sum, state_->motions.size());
}

uint64_t WindowIndex::FingerprintOf(const std::vector<int64_t>& ids,
                                    const std::vector<uint64_t>& content_hashes) {
  MOCAPDB_DCHECK(ids.size() == content_hashes.size(),
                 "WindowIndex::FingerprintOf: ids.size() != content_hashes.size()");
  uint64_t sum = 0;
  for (size_t i = 0; i < ids.size(); ++i) sum += PairHash(ids[i], content_hashes[i]);
  return FinishFingerprint(sum, ids.size());
}

int WindowScaleOf(const WindowIndexOptions& options, int rows) {
  if (rows < options.min_window) return -1;
  int s = 0;
  while (s + 1 < options.scales && (int64_t{options.min_window} << (s + 1)) <= rows) ++s;
  return s;
}

int WindowIndex::ScaleOf(int rows) const { return WindowScaleOf(state_->options, rows); }

int WindowIndex::ScaleFor(int rows) const {
  const int s = ScaleOf(rows);
  return s < 0 ? 0 : state_->window(s);
}

int WindowIndex::scales() const { return state_->options.scales; }

bool WindowIndex::ScaleLoaded(int scale) const {
  return scale >= 0 && scale < scales() && state_->scales[static_cast<size_t>(scale)] != nullptr;
}

Result<std::vector<std::pair<int64_t, float>>> WindowIndex::NearestMotions(
    const FeatureSequence& query, int k, const std::function<bool(int64_t)>& keep) const {
  const State& st = *state_;
  std::vector<std::pair<int64_t, float>> out;
  const int scale = ScaleOf(query.length());
  if (scale < 0 || k <= 0) return out;
  MOCAPDB_RETURN_IF_ERROR(CheckRows(query, st.dims, "the query"));
  if (!ScaleLoaded(scale)) {
    return Status::InvalidArgument(kPlace, "scale " + std::to_string(scale) + " is not loaded");
  }
  const int window = st.window(scale);
  const CoarseIndex& index = *st.scales[static_cast<size_t>(scale)];
  if (index.size() == 0) return out;

  // Pieces of the query, one window long, every window / 8 rows (at most kMaxQueryPieces).
  const int last = query.length() - window;
  int step = std::max(1, window / 8);
  if (last / step + 1 > kMaxQueryPieces)
    step = (last + kMaxQueryPieces - 2) / (kMaxQueryPieces - 1);
  std::vector<int> starts;
  for (int p = 0; p < last; p += step) starts.push_back(p);
  starts.push_back(last);
  const Eigen::MatrixXd prefix = ProjectedPrefix(st.pca, query.features);
  const int length = st.vector_length();
  std::vector<Eigen::VectorXf> pieces(starts.size(), Eigen::VectorXf(length));
  for (size_t p = 0; p < starts.size(); ++p) {
    WindowVector(prefix, starts[p], window, st.options.segments, pieces[p].data());
  }

  // A motion shorter than the query cannot hold it (partial matching skips it).
  const auto keep_window = [&](int64_t window_id) {
    const int64_t id = window_id / kWindowsPerMotion;
    const auto it = st.motions.find(id);
    return it != st.motions.end() && it->second.rows >= query.length() && keep(id);
  };
  std::unordered_map<int64_t, float> best;
  int64_t hits = std::max<int64_t>(16, int64_t{kHitsPerMotion} * k);
  for (;;) {
    best.clear();
    for (const Eigen::VectorXf& piece : pieces) {
      for (const auto& [id, distance] : index.KnnFiltered(
               piece, static_cast<int>(std::min<int64_t>(hits, index.size())), keep_window)) {
        auto [it, inserted] = best.emplace(id / kWindowsPerMotion, distance);
        if (!inserted) it->second = std::min(it->second, distance);
      }
    }
    if (static_cast<int>(best.size()) >= k || hits >= index.size()) break;
    hits *= kWidenFactor;
  }
  out.assign(best.begin(), best.end());
  std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
    return a.second != b.second ? a.second < b.second : a.first < b.first;
  });
  if (static_cast<int>(out.size()) > k) out.resize(static_cast<size_t>(k));
  return out;
}

std::vector<std::string> WindowIndex::Serialize() const {
  const State& st = *state_;
  MOCAPDB_DCHECK(st.CheckAllLoaded().ok(), "WindowIndex::Serialize: a scale is not loaded");
  const std::string pca = EncodePca(st.pca);
  std::string out(kMagic, sizeof(kMagic));
  Put<uint32_t>(&out, kVersion);
  Put<uint32_t>(&out, static_cast<uint32_t>(st.options.min_window));
  Put<uint32_t>(&out, static_cast<uint32_t>(st.options.scales));
  Put<uint32_t>(&out, static_cast<uint32_t>(st.options.segments));
  Put<uint32_t>(&out, static_cast<uint32_t>(st.dims));
  Put<uint32_t>(&out, 0);
  Put<uint64_t>(&out, pca.size());
  Put<uint64_t>(&out, st.motions.size());
  out += pca;
  for (const auto& [id, entry] : st.motions) {
    Put<int64_t>(&out, id);
    Put<int32_t>(&out, entry.rows);
    Put<uint32_t>(&out, 0);
    Put<uint64_t>(&out, entry.hash);
  }
  Put<uint64_t>(&out, internal::Checksum(out));
  std::vector<std::string> parts;
  parts.push_back(std::move(out));
  for (const auto& index : st.scales) parts.push_back(index->Serialize());
  return parts;
}

Result<WindowIndex> WindowIndex::Deserialize(std::string_view bytes,
                                             const CoarseIndexOptions& search) {
  auto corrupt = [](const std::string& what) { return Status::Corruption(kPlace, what); };
  if (bytes.size() < kHeaderBytes + kChecksumBytes) {
    return corrupt("truncated: " + std::to_string(bytes.size()) + " bytes");
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof(kMagic)) != 0) return corrupt("wrong magic");
  const size_t body = bytes.size() - kChecksumBytes;
  if (Get<uint64_t>(bytes.data() + body) != internal::Checksum(bytes.substr(0, body))) {
    return corrupt("checksum mismatch");
  }
  const char* p = bytes.data();
  const uint32_t version = Get<uint32_t>(p + 8);
  if (version != kVersion) return corrupt("unsupported version " + std::to_string(version));
  auto state = std::make_unique<State>();
  WindowIndexOptions& o = state->options;
  o.index = search;
  o.min_window = static_cast<int>(std::min<uint32_t>(Get<uint32_t>(p + 12), 1u << 30));
  o.scales = static_cast<int>(std::min<uint32_t>(Get<uint32_t>(p + 16), 1u << 30));
  o.segments = static_cast<int>(std::min<uint32_t>(Get<uint32_t>(p + 20), 1u << 30));
  state->dims = static_cast<int>(std::min<uint32_t>(Get<uint32_t>(p + 24), 1u << 30));
  const uint64_t pca_bytes = Get<uint64_t>(p + 32);
  const uint64_t motions = Get<uint64_t>(p + 40);
  size_t at = kHeaderBytes;
  if (pca_bytes > body - at) return corrupt("PCA model overruns the blob");
  MOCAPDB_ASSIGN_OR_RETURN(state->pca, DecodePca(bytes.substr(at, pca_bytes)));
  at += pca_bytes;
  o.components = state->pca.output_dims();
  {
    const Status valid = ValidateWindowIndexOptions(o);
    if (!valid.ok()) {
      if (ValidateCoarseIndexOptions(search).ok()) return corrupt(std::string(valid.message()));
      return valid;
    }
  }
  if (state->pca.input_dims() != state->dims) return corrupt("PCA model of another row width");
  if (motions > (body - at) / kMotionBytes) return corrupt("motion table overruns the blob");
  int64_t previous = -1;
  for (uint64_t m = 0; m < motions; ++m, at += kMotionBytes) {
    const int64_t id = Get<int64_t>(p + at);
    const int32_t rows = Get<int32_t>(p + at + 8);
    if (id <= previous || id >= kMaxMotionId || rows < 0) {
      return corrupt("bad motion entry " + std::to_string(m));
    }
    previous = id;
    state->List(id, rows, Get<uint64_t>(p + at + 16));
  }
  if (at != body) return corrupt("trailing bytes");
  state->scales.resize(static_cast<size_t>(o.scales));
  return WindowIndex(std::move(state));
}

Status WindowIndex::LoadScale(int scale, std::string_view bytes) {
  State& st = *state_;
  if (scale < 0 || scale >= scales()) {
    return Status::InvalidArgument(kPlace, "no scale " + std::to_string(scale));
  }
  const std::string place = std::string(kPlace) + ": scale " + std::to_string(scale);
  Result<CoarseIndex> index = CoarseIndex::Deserialize(bytes, st.options.index);
  if (!index.ok()) return Status::Corruption(place, index.status().message());
  int64_t expected = 0;
  for (const auto& [id, entry] : st.motions) {
    const int64_t count = WindowCount(entry.rows, st.window(scale));
    for (int64_t j = 0; j < count; ++j) {
      if (!index->Contains(id * kWindowsPerMotion + j)) {
        return Status::Corruption(place, "lacks a window of motion " + std::to_string(id));
      }
    }
    expected += count;
  }
  if (index->size() != expected || (index->size() > 0 && index->dims() != st.vector_length())) {
    return Status::Corruption(place, "does not match its motions");
  }
  st.scales[static_cast<size_t>(scale)] = std::make_unique<CoarseIndex>(std::move(index).value());
  return Status::Ok();
}

}  // namespace mocapdb::engine
