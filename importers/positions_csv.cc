// Positions CSV writer: see positions_csv.h.
#include "importers/positions_csv.h"

#include <charconv>
#include <cmath>

#include "model/status.h"

namespace mocapdb {
namespace {

template <typename T>
void AppendNumber(std::string* out, T v) {
  char buffer[32];
  const auto [ptr, ec] = std::to_chars(buffer, buffer + sizeof(buffer), v);
  out->append(buffer, ptr);
}

void AppendField(std::string* out, const std::string& text) {
  if (text.find_first_of(",\"\r\n") == std::string::npos) {
    *out += text;
    return;
  }
  *out += '"';
  for (char c : text) {
    if (c == '"') *out += '"';
    *out += c;
  }
  *out += '"';
}

}  // namespace

std::string WritePositionsCsv(const Motion& motion, int first, int last) {
  MOCAPDB_DCHECK(0 <= first && first <= last && last < motion.frame_count,
                 "WritePositionsCsv: frame range outside the motion");
  const int joints = motion.joint_count();
  MOCAPDB_DCHECK(
      motion.positions.rows() == motion.frame_count && motion.positions.cols() == 3 * joints,
      "WritePositionsCsv: positions must be frame_count x (3 * joint_count)");
  std::string out;
  out.reserve(static_cast<size_t>(last - first + 2) * (16 + 30 * static_cast<size_t>(joints)));
  out += "frame,time_s";
  static constexpr const char* kAxes[] = {"_x", "_y", "_z"};
  for (const Joint& joint : motion.skeleton.joints) {
    for (const char* axis : kAxes) {
      out += ',';
      AppendField(&out, joint.name + axis);
    }
  }
  out += '\n';
  for (int f = first; f <= last; ++f) {
    AppendNumber(&out, f);
    out += ',';
    AppendNumber(&out, motion.frame_rate_hz > 0 ? f / motion.frame_rate_hz : 0.0);
    const float* row = motion.positions.row(f).data();
    for (int c = 0; c < 3 * joints; ++c) {
      out += ',';
      if (!std::isnan(row[c])) AppendNumber(&out, row[c]);
    }
    out += '\n';
  }
  return out;
}

}  // namespace mocapdb
