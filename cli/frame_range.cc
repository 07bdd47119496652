// --frames A:B parsing: see frame_range.h.
#include "cli/frame_range.h"

#include <charconv>
#include <string>

namespace mocapdb::cli {
namespace {

bool ParseIndex(std::string_view text, int* out) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  auto [ptr, ec] = std::from_chars(text.data(), end, *out);
  return ec == std::errc() && ptr == end && *out >= 0;
}

}  // namespace

Result<std::pair<int, int>> ParseFrameRange(std::string_view spec, int frame_count) {
  const std::string where = "--frames " + std::string(spec);
  if (frame_count <= 0) return Status::InvalidArgument(where, "the motion has no frames");
  int first = 0;
  int last = frame_count - 1;
  const size_t colon = spec.find(':');
  if (spec.empty()) return std::make_pair(first, last);
  if (colon == std::string_view::npos) {
    if (!ParseIndex(spec, &first)) {
      return Status::InvalidArgument(where, "expected A:B with 0-based frame numbers");
    }
    last = first;
  } else {
    const std::string_view a = spec.substr(0, colon);
    const std::string_view b = spec.substr(colon + 1);
    if ((!a.empty() && !ParseIndex(a, &first)) || (!b.empty() && !ParseIndex(b, &last))) {
      return Status::InvalidArgument(where, "expected A:B with 0-based frame numbers");
    }
  }
  if (last < first) return Status::InvalidArgument(where, "the range is empty (B < A)");
  if (last >= frame_count) {
    return Status::InvalidArgument(where,
                                   "the motion has frames 0:" + std::to_string(frame_count - 1));
  }
  return std::make_pair(first, last);
}

}  // namespace mocapdb::cli
