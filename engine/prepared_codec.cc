// Binary form of Prepared: see prepared_codec.h for the layout.
#include "engine/prepared_codec.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstring>
#include <limits>
#include <type_traits>

namespace mocapdb::engine {
namespace {

constexpr char kPlace[] = "prepared blob";
constexpr char kMagic[4] = {'M', 'C', 'P', 'R'};

template <typename T>
T ToLittle(T v) {
  if constexpr (std::endian::native == std::endian::little) {
    return v;
  } else {
    using U = std::conditional_t<sizeof(T) == 8, std::uint64_t, std::uint32_t>;
    U u;
    std::memcpy(&u, &v, sizeof(u));
    u = sizeof(T) == 8 ? __builtin_bswap64(u) : __builtin_bswap32(static_cast<std::uint32_t>(u));
    std::memcpy(&v, &u, sizeof(u));
    return v;
  }
}

template <typename T>
void Put(std::string* out, T v) {
  v = ToLittle(v);
  char buf[sizeof(T)];
  std::memcpy(buf, &v, sizeof(T));
  out->append(buf, sizeof(T));
}

// Appends `count` values of T from `data` in little-endian order.
template <typename T>
void PutArray(std::string* out, const T* data, size_t count) {
  if (count == 0) return;  // data may be null
  if constexpr (std::endian::native == std::endian::little) {
    out->append(reinterpret_cast<const char*>(data), count * sizeof(T));
  } else {
    for (size_t i = 0; i < count; ++i) Put(out, data[i]);
  }
}

std::uint32_t Checked32(Eigen::Index v) {
  MOCAPDB_DCHECK(v >= 0 && v <= std::numeric_limits<std::int32_t>::max(),
                 "EncodePrepared: size does not fit 32 bits");
  return static_cast<std::uint32_t>(v);
}

void PutSequence(std::string* out, const FeatureSequence& seq) {
  MOCAPDB_DCHECK(seq.frames.size() == static_cast<size_t>(seq.features.rows()),
                 "EncodePrepared: frames and rows differ");
  Put(out, Checked32(seq.features.rows()));
  Put(out, Checked32(seq.features.cols()));
  Put(out, static_cast<std::int32_t>(seq.source_frames));
  Put(out, seq.frame_rate_hz);
  PutArray(out, seq.frames.data(), seq.frames.size());
  PutArray(out, seq.features.data(), static_cast<size_t>(seq.features.size()));
}

// Reads values from a byte span, failing with a Corruption that says how many bytes it needed.
class Reader {
 public:
  explicit Reader(std::string_view bytes) : bytes_(bytes) {}

  Status Need(std::uint64_t count, std::string_view what) const {
    if (count <= bytes_.size() - pos_) return Status::Ok();
    return Status::Corruption(kPlace, "truncated: " + std::string(what) + " needs " +
                                          std::to_string(pos_ + count) + " bytes, has " +
                                          std::to_string(bytes_.size()));
  }
  template <typename T>
  T Get() {  // REQUIRES Need(sizeof(T)) checked
    T v;
    std::memcpy(&v, bytes_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return ToLittle(v);
  }
  template <typename T>
  void GetArray(T* data, size_t count) {  // REQUIRES Need(count * sizeof(T)) checked
    if (count == 0) return;               // data may be null
    if constexpr (std::endian::native == std::endian::little) {
      std::memcpy(data, bytes_.data() + pos_, count * sizeof(T));
      pos_ += count * sizeof(T);
    } else {
      for (size_t i = 0; i < count; ++i) data[i] = Get<T>();
    }
  }
  void Skip(std::uint64_t count) { pos_ += count; }  // REQUIRES Need(count) checked
  size_t remaining() const { return bytes_.size() - pos_; }

 private:
  std::string_view bytes_;
  size_t pos_ = 0;
};

// A sequence at `in`: decoded into `seq`, or with `seq` null only its header and size checked
// and its body skipped.
Status GetSequence(Reader* in, std::string_view name, FeatureSequence* seq) {
  const std::string header = std::string(name) + " header";
  MOCAPDB_RETURN_IF_ERROR(in->Need(20, header));
  const std::uint32_t rows = in->Get<std::uint32_t>();
  const std::uint32_t cols = in->Get<std::uint32_t>();
  const std::int32_t source_frames = in->Get<std::int32_t>();
  const double rate_hz = in->Get<double>();
  const auto fault = [name](const std::string& what) {
    return Status::Corruption(kPlace, std::string(name) + ": " + what);
  };
  constexpr std::uint32_t kMax = std::numeric_limits<std::int32_t>::max();
  if (rows > kMax || cols > kMax) {
    return fault(std::to_string(rows) + " x " + std::to_string(cols) + " is too large");
  }
  // Checked before the frames: the message below prints source_frames - 1, which overflowed for
  // INT32_MIN (UBSan; found by fuzz/prepared_codec_fuzz, tests/engine/prepared_codec_fuzz_test.cc).
  if (source_frames < 0) {
    return fault("source frame count " + std::to_string(source_frames) + " is negative");
  }
  if (!(std::isfinite(rate_hz) && rate_hz > 0)) {
    return fault("frame rate " + std::to_string(rate_hz) + " is not positive");
  }
  // 64-bit arithmetic: rows * cols * 4 cannot overflow.
  const std::uint64_t body = 4ull * rows + 4ull * rows * cols;
  MOCAPDB_RETURN_IF_ERROR(in->Need(
      body, std::string(name) + " (" + std::to_string(rows) + " x " + std::to_string(cols) + ")"));
  if (seq == nullptr) {
    in->Skip(body);
    return Status::Ok();
  }
  seq->frames.resize(rows);
  in->GetArray(seq->frames.data(), rows);
  seq->features.resize(rows, cols);
  in->GetArray(seq->features.data(), static_cast<size_t>(rows) * cols);
  seq->source_frames = source_frames;
  seq->frame_rate_hz = rate_hz;
  for (std::uint32_t r = 0; r < rows; ++r) {
    const int f = seq->frames[r];
    if (f < 0 || f >= source_frames || (r > 0 && f <= seq->frames[r - 1])) {
      return fault("frame " + std::to_string(f) + " at row " + std::to_string(r) +
                   " is not increasing within 0.." + std::to_string(source_frames - 1));
    }
  }
  // A flat scan of the values: Eigen's allFinite() walks every column even when there are no
  // rows, so a 52-byte blob claiming 0 x 2^31-1 took 47 s in a sanitizer build (found by
  // fuzz/prepared_codec_fuzz; tests/engine/prepared_codec_fuzz_test.cc).
  const float* values = seq->features.data();
  for (Eigen::Index i = 0; i < seq->features.size(); ++i) {
    if (!std::isfinite(values[i])) return fault("a feature value is NaN or inf");
  }
  ComputeNorms(seq);
  return Status::Ok();
}

}  // namespace

std::string EncodePrepared(const Prepared& prepared, std::uint32_t version) {
  MOCAPDB_DCHECK(version == 1 || version == 2, "EncodePrepared: version is 1 or 2");
  std::string out;
  out.reserve(12 + 4 * prepared.joints.size() + 40 +
              4 * static_cast<size_t>(prepared.poses.features.size() + prepared.poses.length() +
                                      prepared.features.features.size() +
                                      prepared.features.length()));
  out.append(kMagic, sizeof(kMagic));
  Put(&out, version);
  Put(&out, Checked32(static_cast<Eigen::Index>(prepared.joints.size())));
  PutArray(&out, prepared.joints.data(), prepared.joints.size());
  const bool features_first = version >= 2;
  PutSequence(&out, features_first ? prepared.features : prepared.poses);
  PutSequence(&out, features_first ? prepared.poses : prepared.features);
  return out;
}

size_t PreparedPrefixBytes(std::string_view head, size_t size, PreparedParts parts) {
  if (parts == PreparedParts::kAll || head.size() < 12 ||
      std::memcmp(head.data(), kMagic, 4) != 0) {
    return size;
  }
  Reader in(head);
  in.Skip(4);
  if (in.Get<std::uint32_t>() != 2) return size;
  const std::uint64_t joints = in.Get<std::uint32_t>();
  if (in.Need(4 * joints + 8, "features header").ok()) {
    in.Skip(4 * joints);
    const std::uint64_t rows = in.Get<std::uint32_t>();
    const std::uint64_t cols = in.Get<std::uint32_t>();
    const std::uint64_t end = 12 + 4 * joints + 20 + 4 * rows + 4 * rows * cols;
    return static_cast<size_t>(std::min<std::uint64_t>(end, size));
  }
  return size;
}

Result<Prepared> DecodePrepared(std::string_view bytes, PreparedParts parts) {
  Reader in(bytes);
  MOCAPDB_RETURN_IF_ERROR(in.Need(12, "header"));
  char magic[4];
  in.GetArray(magic, 4);
  if (std::memcmp(magic, kMagic, 4) != 0) {
    return Status::Corruption(kPlace, "bad magic (not a prepared motion)");
  }
  const std::uint32_t version = in.Get<std::uint32_t>();
  if (version != 1 && version != 2) {
    return Status::Corruption(
        kPlace, "unsupported version " + std::to_string(version) + " (this build reads 1 and 2)");
  }
  const std::uint32_t joints = in.Get<std::uint32_t>();
  MOCAPDB_RETURN_IF_ERROR(in.Need(4ull * joints, std::to_string(joints) + " joints"));
  Prepared out;
  out.joints.resize(joints);
  in.GetArray(out.joints.data(), joints);
  for (std::uint32_t k = 0; k < joints; ++k) {
    if (out.joints[k] < 0 || (k > 0 && out.joints[k] <= out.joints[k - 1])) {
      return Status::Corruption(kPlace, "joint index " + std::to_string(out.joints[k]) + " at " +
                                            std::to_string(k) + " is not ascending");
    }
  }
  const bool all = parts == PreparedParts::kAll;
  if (version == 1) {
    MOCAPDB_RETURN_IF_ERROR(GetSequence(&in, "poses", all ? &out.poses : nullptr));
    MOCAPDB_RETURN_IF_ERROR(GetSequence(&in, "features", &out.features));
  } else {
    MOCAPDB_RETURN_IF_ERROR(GetSequence(&in, "features", &out.features));
    if (!all) return out;
    MOCAPDB_RETURN_IF_ERROR(GetSequence(&in, "poses", &out.poses));
  }
  if (!all) return out;
  // 3J position columns, then any extension columns (PrepareOptions: velocities, trajectory).
  if (out.poses.dims() < 3 * static_cast<int>(joints)) {
    return Status::Corruption(kPlace, "poses have " + std::to_string(out.poses.dims()) +
                                          " columns, fewer than 3 x " + std::to_string(joints) +
                                          " joints");
  }
  if (in.remaining() != 0) {
    return Status::Corruption(kPlace, std::to_string(in.remaining()) + " bytes after the end");
  }
  return out;
}

}  // namespace mocapdb::engine
