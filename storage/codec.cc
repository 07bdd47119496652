// Blob and skeleton encodings of the archive: see internal/codec.h. nlohmann::json is used with
// exceptions disabled at parse time and every access checked, so nothing throws out of here.
#include "storage/internal/codec.h"

#include <bit>
#include <cstdint>
#include <cstring>
#include <nlohmann/json.hpp>

#include "storage/backend.h"

namespace mocapdb::storage::internal {
namespace {

constexpr int kSkeletonTextVersion = 1;
constexpr ChannelType kAllChannelTypes[] = {ChannelType::kXPosition, ChannelType::kYPosition,
                                            ChannelType::kZPosition, ChannelType::kXRotation,
                                            ChannelType::kYRotation, ChannelType::kZRotation};

// Appends `count` floats as little-endian float32.
void AppendFloats(const float* values, size_t count, std::string* out) {
  if (count == 0) return;  // `values` may then be null, which memcpy must not see
  const size_t start = out->size();
  out->resize(start + count * sizeof(float));
  char* dst = out->data() + start;
  if constexpr (std::endian::native == std::endian::little) {
    std::memcpy(dst, values, count * sizeof(float));
  } else {
    for (size_t i = 0; i < count; ++i) {
      const auto bits = std::bit_cast<std::uint32_t>(values[i]);
      for (int b = 0; b < 4; ++b) dst[4 * i + b] = static_cast<char>((bits >> (8 * b)) & 0xff);
    }
  }
}

float ReadFloat(const char* src) {
  if constexpr (std::endian::native == std::endian::little) {
    float value;
    std::memcpy(&value, src, sizeof(value));
    return value;
  } else {
    std::uint32_t bits = 0;
    for (int b = 0; b < 4; ++b)
      bits |= std::uint32_t{static_cast<unsigned char>(src[b])} << (8 * b);
    return std::bit_cast<float>(bits);
  }
}

Status CheckBlobSize(std::string_view what, size_t actual, size_t expected,
                     std::string_view place) {
  if (actual == expected) return Status::Ok();
  return Status::Corruption(place, std::string(what) + " blob has " + std::to_string(actual) +
                                       " bytes, expected " + std::to_string(expected));
}

}  // namespace

std::string EncodePositions(const PoseMatrix& positions) {
  std::string out;
  AppendFloats(positions.data(), static_cast<size_t>(positions.size()), &out);
  return out;
}

std::string EncodeChannels(const std::vector<double>& channels) {
  std::vector<float> narrowed(channels.begin(), channels.end());
  std::string out;
  AppendFloats(narrowed.data(), narrowed.size(), &out);
  return out;
}

Result<MotionBlobs> ValidatedBlobs(const Motion& motion, std::string_view content_hash) {
  MOCAPDB_RETURN_IF_ERROR(ValidateForPut(motion, content_hash));
  return MotionBlobs{EncodePositions(motion.positions), EncodeChannels(motion.channels)};
}

Result<PoseMatrix> DecodePositions(std::string_view blob, int rows, int cols,
                                   std::string_view place) {
  const size_t count = static_cast<size_t>(rows) * static_cast<size_t>(cols);
  MOCAPDB_RETURN_IF_ERROR(CheckBlobSize("positions", blob.size(), count * sizeof(float), place));
  PoseMatrix positions(rows, cols);
  float* dst = positions.data();
  for (size_t i = 0; i < count; ++i) dst[i] = ReadFloat(blob.data() + i * sizeof(float));
  return positions;
}

Result<std::vector<double>> DecodeChannels(std::string_view blob, size_t count,
                                           std::string_view place) {
  MOCAPDB_RETURN_IF_ERROR(CheckBlobSize("channels", blob.size(), count * sizeof(float), place));
  std::vector<double> channels(count);
  for (size_t i = 0; i < count; ++i) channels[i] = ReadFloat(blob.data() + i * sizeof(float));
  return channels;
}

std::string EncodeSkeleton(const Skeleton& skeleton) {
  nlohmann::json joints = nlohmann::json::array();
  for (const Joint& joint : skeleton.joints) {
    nlohmann::json channels = nlohmann::json::array();
    for (ChannelType type : joint.channels) channels.push_back(ChannelTypeName(type));
    joints.push_back({{"name", joint.name},
                      {"parent", joint.parent},
                      {"offset", {joint.offset[0], joint.offset[1], joint.offset[2]}},
                      {"channels", std::move(channels)},
                      {"end_site", joint.end_site}});
  }
  const nlohmann::json doc = {{"version", kSkeletonTextVersion}, {"joints", std::move(joints)}};
  // Names are clean UTF-8 by the importers' rule (importers/clean_name.h); a Motion made in code
  // with other bytes gets U+FFFD for them rather than an exception through Put.
  return doc.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

Result<Skeleton> DecodeSkeleton(std::string_view text, std::string_view place) {
  const nlohmann::json doc = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  const auto bad = [&](std::string fault) {
    return Status::Corruption(place, "skeleton: " + fault);
  };
  if (doc.is_discarded() || !doc.is_object()) return bad("not a JSON object");
  const auto version = doc.find("version");
  if (version == doc.end() || !version->is_number_integer() || *version != kSkeletonTextVersion) {
    return bad("unknown version");
  }
  const auto joints = doc.find("joints");
  if (joints == doc.end() || !joints->is_array()) return bad("no joints array");
  Skeleton skeleton;
  skeleton.joints.reserve(joints->size());
  for (const nlohmann::json& item : *joints) {
    const std::string where = "joint " + std::to_string(skeleton.joints.size());
    if (!item.is_object()) return bad(where + " is not an object");
    const auto name = item.find("name");
    const auto parent = item.find("parent");
    const auto offset = item.find("offset");
    const auto channels = item.find("channels");
    const auto end_site = item.find("end_site");
    if (name == item.end() || !name->is_string() || parent == item.end() ||
        !parent->is_number_integer() || offset == item.end() || !offset->is_array() ||
        offset->size() != 3 || channels == item.end() || !channels->is_array() ||
        end_site == item.end() || !end_site->is_boolean()) {
      return bad(where + " lacks a field or has a mistyped one");
    }
    Joint joint;
    joint.name = name->get<std::string>();
    joint.parent = parent->get<int>();
    if (joint.parent < -1 || joint.parent >= static_cast<int>(skeleton.joints.size())) {
      return bad(where + " has parent " + std::to_string(joint.parent));
    }
    for (int axis = 0; axis < 3; ++axis) {
      if (!(*offset)[axis].is_number()) return bad(where + " has a non-numeric offset");
      joint.offset[axis] = (*offset)[axis].get<double>();
    }
    for (const nlohmann::json& channel : *channels) {
      if (!channel.is_string()) return bad(where + " has a non-text channel");
      const std::string channel_name = channel.get<std::string>();
      bool known = false;
      for (ChannelType type : kAllChannelTypes) {
        if (ChannelTypeName(type) == channel_name) {
          joint.channels.push_back(type);
          known = true;
          break;
        }
      }
      if (!known) return bad(where + " has unknown channel \"" + channel_name + "\"");
    }
    joint.end_site = end_site->get<bool>();
    skeleton.joints.push_back(std::move(joint));
  }
  return skeleton;
}

}  // namespace mocapdb::storage::internal
