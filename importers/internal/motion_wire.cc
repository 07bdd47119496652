// The parent/child byte layout of parsed motions: see motion_wire.h. Fixed-width integers and
// IEEE doubles/floats copied as bytes (both ends are one executable on one machine).
#include "importers/internal/motion_wire.h"

#include <cstdint>
#include <cstring>
#include <type_traits>

namespace mocapdb::internal {
namespace {

class Writer {
 public:
  template <typename T>
  void Put(T value) {
    static_assert(std::is_trivially_copyable_v<T>);
    out_.append(reinterpret_cast<const char*>(&value), sizeof(T));
  }
  void PutString(std::string_view s) {
    Put<uint64_t>(s.size());
    out_.append(s);
  }
  template <typename T>
  void PutArray(const T* data, size_t n) {
    Put<uint64_t>(n);
    if (n > 0) out_.append(reinterpret_cast<const char*>(data), n * sizeof(T));
  }
  std::string Take() { return std::move(out_); }

 private:
  std::string out_;
};

class Reader {
 public:
  explicit Reader(std::string_view in) : in_(in) {}
  template <typename T>
  bool Get(T* value) {
    if (in_.size() < sizeof(T)) return false;
    std::memcpy(value, in_.data(), sizeof(T));
    in_.remove_prefix(sizeof(T));
    return true;
  }
  bool GetString(std::string* s) {
    uint64_t n = 0;
    if (!Get(&n) || n > in_.size()) return false;
    s->assign(in_.substr(0, n));
    in_.remove_prefix(n);
    return true;
  }
  // A count of elements of `size` bytes each, bounded by the bytes left.
  bool GetCount(uint64_t* n, size_t size) { return Get(n) && *n <= in_.size() / size; }
  template <typename T>
  bool GetArray(T* data, uint64_t n) {
    if (n > in_.size() / sizeof(T)) return false;
    if (n == 0) return true;  // `data` of an empty vector may be null, which memcpy must not get
    std::memcpy(data, in_.data(), n * sizeof(T));
    in_.remove_prefix(n * sizeof(T));
    return true;
  }
  bool done() const { return in_.empty(); }

 private:
  std::string_view in_;
};

void PutMotion(const Motion& m, Writer* w) {
  w->PutString(m.name);
  w->PutString(m.source);
  w->PutString(m.format);
  w->Put<uint64_t>(m.skeleton.joints.size());
  for (const Joint& j : m.skeleton.joints) {
    w->PutString(j.name);
    w->Put<int32_t>(j.parent);
    w->PutArray(j.offset.data(), 3);
    w->PutArray(j.channels.data(), j.channels.size());
    w->Put<uint8_t>(j.end_site ? 1 : 0);
  }
  w->Put(m.frame_rate_hz);
  w->Put<int32_t>(m.frame_count);
  w->PutArray(m.channels.data(), m.channels.size());
  w->Put<int64_t>(m.positions.rows());
  w->Put<int64_t>(m.positions.cols());
  w->PutArray(m.positions.data(), static_cast<size_t>(m.positions.size()));
  w->Put<uint64_t>(m.labels.size());
  for (const auto& [key, value] : m.labels) {
    w->PutString(key);
    w->PutString(value);
  }
}

bool GetMotion(Reader* r, Motion* m) {
  uint64_t joints = 0;
  if (!r->GetString(&m->name) || !r->GetString(&m->source) || !r->GetString(&m->format) ||
      !r->GetCount(&joints, 8)) {
    return false;
  }
  m->skeleton.joints.resize(joints);
  for (Joint& j : m->skeleton.joints) {
    int32_t parent = 0;
    uint64_t three = 0, channels = 0;
    uint8_t end_site = 0;
    if (!r->GetString(&j.name) || !r->Get(&parent) || !r->Get(&three) || three != 3 ||
        !r->GetArray(j.offset.data(), 3) || !r->GetCount(&channels, sizeof(ChannelType))) {
      return false;
    }
    j.channels.resize(channels);
    if (!r->GetArray(j.channels.data(), channels) || !r->Get(&end_site)) return false;
    j.parent = parent;
    j.end_site = end_site != 0;
  }
  int32_t frames = 0;
  uint64_t values = 0;
  int64_t rows = 0, cols = 0;
  if (!r->Get(&m->frame_rate_hz) || !r->Get(&frames) || !r->GetCount(&values, sizeof(double))) {
    return false;
  }
  m->frame_count = frames;
  m->channels.resize(values);
  if (!r->GetArray(m->channels.data(), values) || !r->Get(&rows) || !r->Get(&cols)) return false;
  uint64_t cells = 0;
  if (rows < 0 || cols < 0 || !r->GetCount(&cells, sizeof(float)) ||
      cells != static_cast<uint64_t>(rows) * static_cast<uint64_t>(cols)) {
    return false;
  }
  m->positions.resize(rows, cols);
  if (!r->GetArray(m->positions.data(), cells)) return false;
  uint64_t labels = 0;
  if (!r->GetCount(&labels, 16)) return false;
  for (uint64_t i = 0; i < labels; ++i) {
    std::string key, value;
    if (!r->GetString(&key) || !r->GetString(&value)) return false;
    m->labels[key] = value;
  }
  return true;
}

}  // namespace

std::string EncodeMotions(const Result<std::vector<Motion>>& result) {
  Writer w;
  w.Put<int32_t>(static_cast<int32_t>(result.status().code()));
  if (!result.ok()) {
    w.PutString(result.status().message());
    return w.Take();
  }
  w.Put<uint64_t>(result->size());
  for (const Motion& m : *result) PutMotion(m, &w);
  return w.Take();
}

Result<std::vector<Motion>> DecodeMotions(std::string_view bytes, std::string_view source_name) {
  const Status malformed = Status::Corruption(
      source_name, "the parsing child sent " + std::to_string(bytes.size()) +
                       " bytes that do not decode as motions (it stopped half-way)");
  Reader r(bytes);
  int32_t code = 0;
  if (!r.Get(&code) || code < 0 || code > static_cast<int32_t>(StatusCode::kInternal)) {
    return malformed;
  }
  if (code != 0) {
    std::string message;
    if (!r.GetString(&message) || !r.done()) return malformed;
    return Status(static_cast<StatusCode>(code), message, "");
  }
  uint64_t count = 0;
  if (!r.GetCount(&count, 8)) return malformed;
  std::vector<Motion> motions(count);
  for (Motion& m : motions) {
    if (!GetMotion(&r, &m)) return malformed;
  }
  if (!r.done()) return malformed;
  return motions;
}

}  // namespace mocapdb::internal
