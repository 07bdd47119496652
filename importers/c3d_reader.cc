// The C3D reader: see c3d_reader.h. A Decoder reads 16-bit integers and 32-bit floats in the
// file's processor encoding at checked offsets; the parameter walk collects every parameter of
// every group (by group id, resolved to names at the end, since groups may follow their
// parameters); the point data is decoded frame by frame into the pose matrix.
#include "importers/c3d_reader.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <limits>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "importers/clean_name.h"
#include "importers/internal/marker_names.h"

namespace mocapdb {
namespace {

constexpr size_t kBlockBytes = 512;
constexpr std::uint8_t kHeaderKey = 0x50;

enum class Processor : std::uint8_t { kIntel = 84, kDec = 85, kMips = 86 };

class Decoder {
 public:
  Decoder(std::string_view bytes, Processor processor) : bytes_(bytes), processor_(processor) {}

  // REQUIRES: offset + 2 <= size (callers check).
  std::int16_t I16(size_t offset) const {
    const auto b0 = Byte(offset);
    const auto b1 = Byte(offset + 1);
    const std::uint16_t u = processor_ == Processor::kMips
                                ? static_cast<std::uint16_t>(b0 << 8 | b1)
                                : static_cast<std::uint16_t>(b1 << 8 | b0);
    return static_cast<std::int16_t>(u);
  }
  std::uint16_t U16(size_t offset) const { return static_cast<std::uint16_t>(I16(offset)); }

  // REQUIRES: offset + 4 <= size.
  float F32(size_t offset) const {
    std::uint8_t b[4];
    for (int i = 0; i < 4; ++i) b[i] = Byte(offset + i);
    std::uint32_t u = 0;
    switch (processor_) {
      case Processor::kIntel:
        u = static_cast<std::uint32_t>(b[0]) | static_cast<std::uint32_t>(b[1]) << 8 |
            static_cast<std::uint32_t>(b[2]) << 16 | static_cast<std::uint32_t>(b[3]) << 24;
        break;
      case Processor::kMips:
        u = static_cast<std::uint32_t>(b[3]) | static_cast<std::uint32_t>(b[2]) << 8 |
            static_cast<std::uint32_t>(b[1]) << 16 | static_cast<std::uint32_t>(b[0]) << 24;
        break;
      case Processor::kDec: {
        // VAX F-floating: word 0 (bytes 0-1) holds sign, exponent and the high fraction bits,
        // word 1 the low fraction bits; value 0.1f x 2^(e-128) = 1.f x 2^(e-129).
        u = static_cast<std::uint32_t>(b[2]) | static_cast<std::uint32_t>(b[3]) << 8 |
            static_cast<std::uint32_t>(b[0]) << 16 | static_cast<std::uint32_t>(b[1]) << 24;
        if (((u >> 23) & 0xFF) == 0) return 0.0f;  // zero (or a reserved operand)
        float f;
        std::memcpy(&f, &u, sizeof(f));
        return f / 4.0f;
      }
    }
    float f;
    std::memcpy(&f, &u, sizeof(f));
    return f;
  }

  std::uint8_t Byte(size_t offset) const { return static_cast<std::uint8_t>(bytes_[offset]); }
  size_t size() const { return bytes_.size(); }
  bool Has(size_t offset, size_t count) const {
    return offset <= bytes_.size() && count <= bytes_.size() - offset;
  }
  std::string_view Text(size_t offset, size_t count) const { return bytes_.substr(offset, count); }

 private:
  std::string_view bytes_;
  Processor processor_;
};

struct Parameter {
  int group_id = 0;
  std::string name;
  int type = 0;  // -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  size_t data_offset = 0;  // in the file
  size_t element_count = 0;
};

std::string Upper(std::string_view s) {
  std::string out(s);
  for (char& c : out) {
    if (c >= 'a' && c <= 'z') c = static_cast<char>(c - 'a' + 'A');
  }
  return out;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\0' || s.front() == '\t')) {
    s.remove_prefix(1);
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\0' || s.back() == '\t')) {
    s.remove_suffix(1);
  }
  return s;
}

class Parameters {
 public:
  explicit Parameters(const Decoder& decoder) : decoder_(decoder) {}

  void AddGroup(int id, std::string name) { groups_[id] = std::move(name); }
  void Add(Parameter p) { parameters_.push_back(std::move(p)); }

  const Parameter* Find(std::string_view group, std::string_view name) const {
    for (const Parameter& p : parameters_) {
      auto g = groups_.find(p.group_id);
      if (g != groups_.end() && g->second == group && p.name == name) return &p;
    }
    return nullptr;
  }

  // Element `index` of a numeric parameter; nullopt when absent, of char type or too short.
  std::optional<double> Number(std::string_view group, std::string_view name,
                               size_t index = 0) const {
    const Parameter* p = Find(group, name);
    if (p == nullptr || index >= p->element_count) return std::nullopt;
    switch (p->type) {
      case 1:
        return decoder_.Byte(p->data_offset + index);
      case 2:
        return decoder_.I16(p->data_offset + 2 * index);
      case 4:
        return decoder_.F32(p->data_offset + 4 * index);
      default:
        return std::nullopt;
    }
  }

  // A count stored as int16 read as unsigned (writers store 32768..65535 as negative).
  std::optional<double> Count(std::string_view group, std::string_view name) const {
    const Parameter* p = Find(group, name);
    if (p != nullptr && p->type == 2 && p->element_count >= 1) {
      return decoder_.U16(p->data_offset);
    }
    return Number(group, name);
  }

  // The strings of a char parameter of dims (length, count, ...): count strings of length.
  std::vector<std::string> Strings(std::string_view group, std::string_view name) const {
    std::vector<std::string> out;
    const Parameter* p = Find(group, name);
    if (p == nullptr || p->type != -1) return out;
    if (p->dims.empty()) {
      out.emplace_back(Trim(decoder_.Text(p->data_offset, p->element_count)));
      return out;
    }
    const size_t length = static_cast<size_t>(p->dims[0]);
    if (length == 0) return out;
    const size_t count = p->element_count / length;
    for (size_t i = 0; i < count; ++i) {
      out.emplace_back(Trim(decoder_.Text(p->data_offset + i * length, length)));
    }
    return out;
  }

 private:
  const Decoder& decoder_;
  std::map<int, std::string> groups_;
  std::vector<Parameter> parameters_;
};

std::string Place(std::string_view source, size_t offset) {
  return std::string(source) + ": byte " + std::to_string(offset);
}

// Walks the parameter records from `start` (the first record, after the 4-byte section header).
Status ReadParameters(const Decoder& d, std::string_view source, size_t start, size_t end,
                      Parameters* out) {
  size_t pos = start;
  while (pos + 2 <= end) {
    const auto name_length = static_cast<std::int8_t>(d.Byte(pos));
    const auto group_id = static_cast<std::int8_t>(d.Byte(pos + 1));
    if (name_length == 0 || group_id == 0) break;                 // the end of the parameters
    const size_t n = static_cast<size_t>(std::abs(name_length));  // negative: locked
    const size_t offset_at = pos + 2 + n;
    if (!d.Has(pos + 2, n + 2)) {
      return Status::Corruption(Place(source, pos),
                                "parameter record runs past the end of "
                                "the file");
    }
    const std::string name = Upper(Trim(d.Text(pos + 2, n)));
    const std::string shown = CleanName(name);  // messages carry no raw bytes of a damaged file
    const std::int16_t next = d.I16(offset_at);
    const size_t body = offset_at + 2;
    size_t own_end = 0;  // where the record ends by its own description length, 0 if unknown
    if (group_id < 0) {
      out->AddGroup(-group_id, name);
      if (d.Has(body, 1)) own_end = body + 1 + d.Byte(body);
    } else {
      Parameter p;
      p.group_id = group_id;
      p.name = name;
      if (!d.Has(body, 2)) {
        return Status::Corruption(Place(source, body),
                                  "parameter " + shown + " runs past the end of the file");
      }
      p.type = static_cast<std::int8_t>(d.Byte(body));
      const int dim_count = d.Byte(body + 1);
      if (p.type != -1 && p.type != 1 && p.type != 2 && p.type != 4) {
        return Status::Corruption(Place(source, body), "parameter " + shown + " has unknown type " +
                                                           std::to_string(p.type));
      }
      if (dim_count > 7 || !d.Has(body + 2, static_cast<size_t>(dim_count))) {
        return Status::Corruption(
            Place(source, body + 1),
            "parameter " + shown + " has a bad dimension count " + std::to_string(dim_count));
      }
      size_t elements = 1;
      for (int k = 0; k < dim_count; ++k) {
        p.dims.push_back(d.Byte(body + 2 + k));
        elements *= static_cast<size_t>(p.dims.back());  // at most 255^7 < 2^56
      }
      p.element_count = elements;
      p.data_offset = body + 2 + dim_count;
      const size_t element_bytes = static_cast<size_t>(std::abs(p.type));
      if (elements > d.size() || !d.Has(p.data_offset, elements * element_bytes)) {
        return Status::Corruption(Place(source, p.data_offset),
                                  "parameter " + shown + " data (" +
                                      std::to_string(elements * element_bytes) +
                                      " bytes) runs past the end of the file");
      }
      const size_t description_at = p.data_offset + elements * element_bytes;
      if (d.Has(description_at, 1)) own_end = description_at + 1 + d.Byte(description_at);
      out->Add(std::move(p));
    }
    if (next == 0) break;  // the last record
    if (next < 0) {
      return Status::Corruption(Place(source, offset_at),
                                "parameter " + shown + " points backwards to the next record");
    }
    pos = offset_at + static_cast<size_t>(next);
    if (pos >= end && own_end != 0 && own_end < end) {
      // The offset leaves the parameter section (sgi_real.c3d stores POINT:LABELS's offset
      // little-endian in a big-endian file): the record's own size says where the next starts.
      pos = own_end;
    }
  }
  return Status::Ok();
}

// Trimmed, unique, never empty marker names.
std::vector<std::string> UniqueMarkerNames(std::vector<std::string> raw) {
  std::vector<std::string> trimmed;
  for (const std::string& name : raw) trimmed.emplace_back(Trim(name));
  return internal::UniqueMarkerNames(std::move(trimmed));
}

}  // namespace

Result<Motion> ParseC3d(std::string_view bytes, std::string_view source_name) {
  if (bytes.size() < kBlockBytes) {
    return Status::Corruption(Place(source_name, bytes.size()),
                              "file of " + std::to_string(bytes.size()) +
                                  " bytes is shorter than the 512-byte C3D header");
  }
  if (static_cast<std::uint8_t>(bytes[1]) != kHeaderKey) {
    return Status::InvalidArgument(Place(source_name, 1),
                                   "not a C3D file (second byte is not 0x50)");
  }
  const size_t parameter_block = static_cast<std::uint8_t>(bytes[0]);
  const size_t parameter_start = (parameter_block == 0 ? 0 : parameter_block - 1) * kBlockBytes;
  if (parameter_block < 2 || parameter_start + 4 > bytes.size()) {
    return Status::Corruption(
        Place(source_name, 0),
        "parameter block " + std::to_string(parameter_block) + " is outside the file");
  }
  const std::uint8_t processor_byte = static_cast<std::uint8_t>(bytes[parameter_start + 3]);
  if (processor_byte < 84 || processor_byte > 86) {
    return Status::Corruption(Place(source_name, parameter_start + 3),
                              "unknown processor type " + std::to_string(processor_byte) +
                                  " (expected 84 Intel, 85 DEC or 86 MIPS)");
  }
  const Decoder d(bytes, static_cast<Processor>(processor_byte));
  const size_t parameter_blocks = static_cast<std::uint8_t>(bytes[parameter_start + 2]);

  // Header words (1-based word w at byte 2 * (w - 1)).
  const std::uint16_t header_points = d.U16(2);
  const std::uint16_t header_analog = d.U16(4);
  const std::uint16_t header_first = d.U16(6);
  const std::uint16_t header_last = d.U16(8);
  const float header_scale = d.F32(12);
  const std::uint16_t header_data_start = d.U16(16);
  const float header_rate = d.F32(20);

  Parameters params(d);
  const size_t section_end =
      parameter_blocks == 0
          ? bytes.size()
          : std::min(bytes.size(), parameter_start + parameter_blocks * kBlockBytes);
  MOCAPDB_RETURN_IF_ERROR(
      ReadParameters(d, source_name, parameter_start + 4, section_end, &params));

  const size_t points = static_cast<size_t>(params.Count("POINT", "USED").value_or(header_points));
  if (points == 0) {
    // Some writers (Vicon Nexus, Visual3D) store joint angles in a ROTATION group and no points.
    if (const auto rotations = params.Count("ROTATION", "USED"); rotations && *rotations > 0) {
      return Status::NotSupported(
          Place(source_name, 2),
          "no 3-D points, only rotations (ROTATION:USED = " +
              std::to_string(static_cast<int>(*rotations)) +
              "): mocapdb compares joint positions, and a C3D file's rotations come without the "
              "skeleton's bone lengths");
    }
    return Status::NotSupported(Place(source_name, 2),
                                "no 3-D points (POINT:USED and header word 2 are 0): an "
                                "analog-only file is not a motion");
  }
  double scale = params.Number("POINT", "SCALE").value_or(0.0);
  if (scale == 0.0 || !std::isfinite(scale)) scale = header_scale;
  const bool float_data = scale < 0;
  scale = std::abs(scale);
  double rate = params.Number("POINT", "RATE").value_or(0.0);
  if (!(rate > 0) || !std::isfinite(rate)) rate = header_rate;
  if (!(rate > 0) || !std::isfinite(rate)) {
    return Status::Corruption(Place(source_name, 20),
                              "no frame rate (POINT:RATE and the header's rate are not positive)");
  }

  // Data start: the parameter when it points past the parameter section and into the file.
  const size_t parameter_end_block = parameter_block + std::max<size_t>(parameter_blocks, 1);
  size_t data_block = 0;
  if (const auto p = params.Count("POINT", "DATA_START")) {
    const auto b = static_cast<size_t>(*p);
    if (b >= parameter_end_block && (b - 1) * kBlockBytes < bytes.size()) data_block = b;
  }
  if (data_block == 0) data_block = header_data_start;
  if (data_block < 2 || (data_block - 1) * kBlockBytes > bytes.size()) {
    return Status::Corruption(
        Place(source_name, 16),
        "data start block " + std::to_string(data_block) + " is outside the file");
  }
  const size_t data_start = (data_block - 1) * kBlockBytes;

  // Frames.
  if (header_last < header_first) {
    return Status::InvalidArgument(Place(source_name, 8),
                                   "last frame " + std::to_string(header_last) +
                                       " before first frame " + std::to_string(header_first));
  }
  size_t frames = static_cast<size_t>(header_last - header_first) + 1;
  const auto start_lo = params.Number("TRIAL", "ACTUAL_START_FIELD", 0);
  const auto start_hi = params.Number("TRIAL", "ACTUAL_START_FIELD", 1);
  const auto end_lo = params.Number("TRIAL", "ACTUAL_END_FIELD", 0);
  const auto end_hi = params.Number("TRIAL", "ACTUAL_END_FIELD", 1);
  if (start_lo && start_hi && end_lo && end_hi) {
    auto word = [](double v) {
      return static_cast<std::uint32_t>(static_cast<std::uint16_t>(static_cast<std::int32_t>(v)));
    };
    const std::uint32_t first = word(*start_lo) | word(*start_hi) << 16;
    const std::uint32_t last = word(*end_lo) | word(*end_hi) << 16;
    if (last >= first && last - first + 1 > frames) frames = last - first + 1;
  } else if (const auto long_frames = params.Number("POINT", "LONG_FRAMES")) {
    if (*long_frames > static_cast<double>(frames) && *long_frames < 4.0e9) {
      frames = static_cast<size_t>(*long_frames);
    }
  } else if (const auto point_frames = params.Count("POINT", "FRAMES")) {
    if (*point_frames > static_cast<double>(frames)) frames = static_cast<size_t>(*point_frames);
  }
  const size_t header_frames = static_cast<size_t>(header_last - header_first) + 1;

  const size_t analog_values = header_analog;
  const size_t value_bytes = float_data ? 4 : 2;
  const size_t frame_bytes = (4 * points + analog_values) * value_bytes;
  {
    const size_t available = (bytes.size() - data_start) / frame_bytes;
    // A parameter that claims more frames than the data holds yields to the header's count.
    if (frames > available && header_frames <= available) frames = header_frames;
    if (frames > available) {
      const size_t begin = data_start + available * frame_bytes;
      return Status::Corruption(
          Place(source_name, begin),
          "frame " + std::to_string(available + 1) + " of " + std::to_string(frames) +
              " needs bytes " + std::to_string(begin) + ".." + std::to_string(begin + frame_bytes) +
              ", the file has " + std::to_string(bytes.size()));
    }
  }
  if (frames > static_cast<size_t>(std::numeric_limits<int>::max())) {
    return Status::Corruption(Place(source_name, 8), "too many frames");
  }

  Motion motion;
  motion.source = std::string(source_name);
  motion.name = std::filesystem::path(std::string(source_name)).stem().string();
  motion.format = "c3d";
  motion.frame_rate_hz = rate;

  std::vector<std::string> labels = params.Strings("POINT", "LABELS");
  for (int k = 2; labels.size() < points; ++k) {
    const std::vector<std::string> more = params.Strings("POINT", "LABELS" + std::to_string(k));
    if (more.empty()) break;
    labels.insert(labels.end(), more.begin(), more.end());
  }
  labels.resize(points);
  for (std::string& name : UniqueMarkerNames(std::move(labels))) {
    Joint joint;
    joint.name = std::move(name);
    motion.skeleton.joints.push_back(std::move(joint));
  }
  const std::vector<std::string> units = params.Strings("POINT", "UNITS");
  if (!units.empty() && !units[0].empty()) motion.labels["units"] = units[0];

  motion.frame_count = static_cast<int>(frames);
  const float nan = std::numeric_limits<float>::quiet_NaN();
  motion.positions.resize(motion.frame_count, static_cast<Eigen::Index>(3 * points));
  for (int f = 0; f < motion.frame_count; ++f) {
    size_t at = data_start + static_cast<size_t>(f) * frame_bytes;
    for (size_t p = 0; p < points; ++p, at += 4 * value_bytes) {
      double xyz[3];
      double residual;
      if (float_data) {
        for (int a = 0; a < 3; ++a) xyz[a] = d.F32(at + 4 * a);
        residual = d.F32(at + 12);
      } else {
        for (int a = 0; a < 3; ++a) xyz[a] = d.I16(at + 2 * a) * scale;
        residual = d.I16(at + 6);
      }
      const bool valid =
          residual >= 0 && std::isfinite(xyz[0]) && std::isfinite(xyz[1]) && std::isfinite(xyz[2]);
      for (int a = 0; a < 3; ++a) {
        motion.positions(f, static_cast<Eigen::Index>(3 * p + a)) =
            valid ? static_cast<float>(xyz[a]) : nan;
      }
    }
  }
  return motion;
}

}  // namespace mocapdb
