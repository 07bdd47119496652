// Binary FBX node records rewritten with their sentinels: see fbx_binary.h.
#include "importers/fbx_binary.h"

#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

namespace mocapdb {
namespace {

constexpr std::string_view kMagic{"Kaydara FBX Binary  \0\x1a\0", 23};
constexpr size_t kHeaderSize = 27;  // the magic and the uint32 version
constexpr int kMaxDepth = 64;
constexpr uint32_t kWideVersion = 7500;  // from here on, offsets and counts are uint64
// The footer's id and closing magic, as FBX 7.x writers put them.
constexpr unsigned char kFooterId[16] = {0xfa, 0xbc, 0xab, 0x09, 0xd0, 0xc8, 0xd4, 0x66,
                                         0xb1, 0x76, 0xfb, 0x83, 0x1c, 0xf7, 0x26, 0x7e};
constexpr unsigned char kFooterMagic[16] = {0xf8, 0x5a, 0x8c, 0x6a, 0xde, 0xf5, 0xd9, 0x7e,
                                            0xec, 0xe9, 0x0c, 0xe3, 0x75, 0x8f, 0x29, 0x0b};
constexpr size_t kFooterZeros = 120;

struct Node {
  std::string_view name;
  uint64_t property_count = 0;
  std::string properties;  // the property bytes, copied as they are (but the frame rate's)
  std::vector<Node> children;
};

// FBX's TimeMode of the standard rates (FbxTime::EMode); another rate is kCustomTimeMode with
// CustomFrameRate.
constexpr struct {
  double rate_hz;
  int32_t mode;
} kTimeModes[] = {{120, 1}, {100, 2}, {60, 3},    {50, 4},  {48, 5}, {30, 6},
                  {25, 10}, {24, 11}, {1000, 12}, {96, 15}, {72, 16}};
constexpr int32_t kCustomTimeMode = 14;

// The name of a "P" property record (its first property, a string), or "".
std::string_view PropertyName(const Node& node) {
  if (node.name != "P" || node.properties.size() < 5 || node.properties[0] != 'S') return {};
  uint32_t size = 0;
  std::memcpy(&size, node.properties.data() + 1, 4);  // little-endian, as the machine
  if (size > node.properties.size() - 5) return {};
  return std::string_view(node.properties).substr(5, size);
}

// Replaces the last property of a "P" record, of type `code` and `size` bytes, by `value`;
// false when the last property is not of that type.
bool SetLastProperty(Node* node, char code, const void* value, size_t size) {
  std::string& p = node->properties;
  if (p.size() < size + 1 || p[p.size() - size - 1] != code) return false;
  std::memcpy(p.data() + p.size() - size, value, size);
  return true;
}

// Sets GlobalSettings' TimeMode and CustomFrameRate to `rate_hz` (assimp writes 24 Hz whatever
// the keys), in the tree under `nodes`. False when a record is not as assimp writes it.
bool SetFrameRate(std::vector<Node>* nodes, double rate_hz) {
  int32_t mode = kCustomTimeMode;
  for (const auto& m : kTimeModes) {
    if (m.rate_hz == rate_hz) mode = m.mode;
  }
  for (Node& top : *nodes) {
    if (top.name != "GlobalSettings") continue;
    for (Node& group : top.children) {
      if (group.name != "Properties70") continue;
      for (Node& p : group.children) {
        const std::string_view name = PropertyName(p);
        if (name == "TimeMode" && !SetLastProperty(&p, 'I', &mode, sizeof(mode))) return false;
        if (name == "CustomFrameRate" && !SetLastProperty(&p, 'D', &rate_hz, sizeof(rate_hz))) {
          return false;
        }
      }
    }
  }
  return true;
}

class Reader {
 public:
  Reader(std::string_view bytes, bool wide) : bytes_(bytes), wide_(wide) {}

  size_t record_header() const { return (wide_ ? 3 * 8 : 3 * 4) + 1; }

  // Reads the nodes from `at` up to `end` (or a sentinel) into `out`; sets *next to the byte after
  // them (after the sentinel when there is one).
  Status ReadList(size_t at, size_t end, int depth, std::vector<Node>* out, size_t* next) const {
    if (depth > kMaxDepth) return Fault("nesting deeper than 64", at);
    while (at < end) {
      if (end - at < record_header()) return Fault("a node record cut short", at);
      const uint64_t node_end = Word(at);
      if (node_end == 0) {  // a sentinel: the list ends
        *next = at + record_header();
        return Status::Ok();
      }
      Node node;
      node.property_count = Word(at + Width());
      const uint64_t property_bytes = Word(at + 2 * Width());
      const size_t name_size = static_cast<unsigned char>(bytes_[at + 3 * Width()]);
      const size_t name_at = at + record_header();
      if (node_end > end || node_end < name_at + name_size ||
          property_bytes > node_end - name_at - name_size) {
        return Fault("an end offset outside its parent or before its properties", at);
      }
      node.name = bytes_.substr(name_at, name_size);
      const size_t properties_at = name_at + name_size;
      node.properties = std::string(bytes_.substr(properties_at, property_bytes));
      size_t after = 0;
      MOCAPDB_RETURN_IF_ERROR(
          ReadList(properties_at + property_bytes, node_end, depth + 1, &node.children, &after));
      out->push_back(std::move(node));
      at = node_end;
    }
    *next = at;
    return Status::Ok();
  }

 private:
  size_t Width() const { return wide_ ? 8 : 4; }
  uint64_t Word(size_t at) const {
    uint64_t v = 0;
    for (size_t i = Width(); i-- > 0;) v = (v << 8) | static_cast<unsigned char>(bytes_[at + i]);
    return v;
  }
  static Status Fault(const std::string& what, size_t at) {
    return Status::Internal("assimp's binary FBX", what + " at byte " + std::to_string(at));
  }

  std::string_view bytes_;
  bool wide_;
};

class Writer {
 public:
  explicit Writer(bool wide) : wide_(wide) {}

  void Raw(std::string_view bytes) { out_.append(bytes); }
  void Zeros(size_t n) { out_.append(n, '\0'); }
  void Word(uint64_t v) {
    for (size_t i = 0; i < (wide_ ? 8u : 4u); ++i) out_.push_back(static_cast<char>(v >> (8 * i)));
  }
  void Sentinel() { Zeros(wide_ ? 25 : 13); }

  void WriteNode(const Node& node, std::string_view parent) {
    const size_t start = out_.size();
    Word(0);  // the end offset, set below
    Word(node.property_count);
    Word(node.properties.size());
    out_.push_back(static_cast<char>(node.name.size()));
    Raw(node.name);
    Raw(node.properties);
    for (const Node& child : node.children) WriteNode(child, node.name);
    if (!node.children.empty() || node.property_count == 0 || parent == "Objects") Sentinel();
    const uint64_t end = out_.size();
    for (size_t i = 0; i < (wide_ ? 8u : 4u); ++i)
      out_[start + i] = static_cast<char>(end >> (8 * i));
  }

  std::string Take() { return std::move(out_); }
  size_t size() const { return out_.size(); }

 private:
  bool wide_;
  std::string out_;
};

}  // namespace

Result<std::string> CompleteAssimpBinaryFbx(std::string_view bytes, double frame_rate_hz) {
  if (bytes.size() < kHeaderSize || bytes.substr(0, kMagic.size()) != kMagic) {
    return Status::Internal("assimp's binary FBX", "no binary FBX header at byte 0");
  }
  uint32_t version = 0;
  for (size_t i = 4; i-- > 0;) version = (version << 8) | static_cast<unsigned char>(bytes[23 + i]);
  const bool wide = version >= kWideVersion;
  const Reader reader(bytes, wide);
  // The top-level nodes run up to the first all-zero record; what follows is the footer.
  std::vector<Node> nodes;
  size_t after = 0;
  MOCAPDB_RETURN_IF_ERROR(reader.ReadList(kHeaderSize, bytes.size(), 0, &nodes, &after));
  if (frame_rate_hz > 0 && !SetFrameRate(&nodes, frame_rate_hz)) {
    return Status::Internal("assimp's binary FBX",
                            "GlobalSettings' TimeMode or CustomFrameRate "
                            "is not an integer or a double at byte 0");
  }

  Writer out(wide);
  out.Raw(bytes.substr(0, kHeaderSize));
  for (const Node& node : nodes) out.WriteNode(node, "");
  out.Sentinel();
  out.Raw(std::string_view(reinterpret_cast<const char*>(kFooterId), sizeof(kFooterId)));
  const size_t padding = 16 - out.size() % 16;  // 16 when already aligned
  out.Zeros(padding);
  for (size_t i = 0; i < 4; ++i) out.Raw(std::string(1, static_cast<char>(version >> (8 * i))));
  out.Zeros(kFooterZeros);
  out.Raw(std::string_view(reinterpret_cast<const char*>(kFooterMagic), sizeof(kFooterMagic)));
  if (!wide && out.size() > UINT32_MAX) {
    return Status::Internal("assimp's binary FBX", "too large for the 32-bit offsets of version " +
                                                       std::to_string(version) + " at byte 0");
  }
  return out.Take();
}

}  // namespace mocapdb
