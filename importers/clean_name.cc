// Clean names: see clean_name.h.
#include "importers/clean_name.h"

#include <cstdint>
#include <set>

namespace mocapdb {
namespace {

// The length of the well-formed UTF-8 sequence at `s[i]` (2..4), or 0 when there is none.
size_t SequenceLength(std::string_view s, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<std::uint8_t>(s[k]); };
  const std::uint8_t lead = byte(i);
  size_t n = 0;
  std::uint32_t cp = 0;
  if (lead >= 0xC2 && lead <= 0xDF) {
    n = 2, cp = lead & 0x1F;
  } else if (lead >= 0xE0 && lead <= 0xEF) {
    n = 3, cp = lead & 0x0F;
  } else if (lead >= 0xF0 && lead <= 0xF4) {
    n = 4, cp = lead & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    cp = (cp << 6) | (byte(i + k) & 0x3F);
  }
  const bool overlong = (n == 3 && cp < 0x800) || (n == 4 && cp < 0x10000);
  const bool surrogate = cp >= 0xD800 && cp <= 0xDFFF;
  if (overlong || surrogate || cp > 0x10FFFF) return 0;
  return n;
}

}  // namespace

std::string CleanName(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (size_t i = 0; i < text.size();) {
    const auto b = static_cast<std::uint8_t>(text[i]);
    if (b < 0x80) {
      out += (b < 0x20 || b == 0x7F) ? '?' : static_cast<char>(b);
      ++i;
    } else if (const size_t n = SequenceLength(text, i); n > 0) {
      out.append(text.substr(i, n));
      i += n;
    } else {  // Latin-1
      out += static_cast<char>(0xC0 | (b >> 6));
      out += static_cast<char>(0x80 | (b & 0x3F));
      ++i;
    }
  }
  return out;
}

void CleanNames(Motion* motion) {
  motion->name = CleanName(motion->name);
  std::set<std::string> taken;
  for (Joint& joint : motion->skeleton.joints) {
    const std::string base = CleanName(joint.name);
    std::string name = base;
    for (int k = 2; taken.count(name) > 0; ++k) name = base + "_" + std::to_string(k);
    taken.insert(name);
    joint.name = std::move(name);
  }
  Labels labels;
  for (const auto& [key, value] : motion->labels) labels[CleanName(key)] = CleanName(value);
  motion->labels = std::move(labels);
}

}  // namespace mocapdb
