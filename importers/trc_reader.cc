// The TRC reader: see trc_reader.h. Splits the text into lines and tab-separated fields without
// copying (string_view), parses numbers with std::from_chars. Two passes over the frame rows:
// the first finds the widest row (the marker count), the second fills the pose matrix.
#include "importers/trc_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <filesystem>
#include <limits>
#include <set>
#include <string>
#include <vector>

#include "importers/internal/marker_names.h"

namespace mocapdb {
namespace {

constexpr int kMaxMarkers = 100000;
constexpr double kValuesPerByte = 8.0;

struct Line {
  int number;  // 1-based
  std::string_view text;
};

// Lines without their CR LF or LF ends.
std::vector<Line> SplitLines(std::string_view text) {
  std::vector<Line> lines;
  int number = 0;
  while (!text.empty()) {
    ++number;
    size_t end = text.find('\n');
    std::string_view line = text.substr(0, end);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    lines.push_back({number, line});
    if (end == std::string_view::npos) break;
    text.remove_prefix(end + 1);
  }
  return lines;
}

std::vector<std::string_view> SplitFields(std::string_view line) {
  std::vector<std::string_view> fields;
  while (true) {
    size_t tab = line.find('\t');
    fields.push_back(line.substr(0, tab));
    if (tab == std::string_view::npos) break;
    line.remove_prefix(tab + 1);
  }
  return fields;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t' || s.front() == '\r')) {
    s.remove_prefix(1);
  }
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r')) {
    s.remove_suffix(1);
  }
  return s;
}

bool IsBlank(std::string_view line) { return Trim(line).empty(); }

bool ParseNumber(std::string_view field, double* value) {
  field = Trim(field);
  if (!field.empty() && field.front() == '+') field.remove_prefix(1);
  if (field.empty()) return false;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), *value);
  return ec == std::errc() && ptr == field.data() + field.size() && std::isfinite(*value);
}

bool ParseCount(std::string_view field, long long* value) {
  field = Trim(field);
  if (field.empty()) return false;
  const auto [ptr, ec] = std::from_chars(field.data(), field.data() + field.size(), *value);
  return ec == std::errc() && ptr == field.data() + field.size() && *value >= 0;
}

std::string Place(std::string_view source, int line) {
  return std::string(source) + ":" + std::to_string(line);
}

// Trimmed, unique, never empty marker names ("marker_N" for an empty one, "_2".. for repeats).
std::vector<std::string> UniqueMarkerNames(const std::vector<std::string>& raw) {
  std::vector<std::string> trimmed;
  for (const std::string& name : raw) trimmed.emplace_back(Trim(name));
  return internal::UniqueMarkerNames(std::move(trimmed));
}

}  // namespace

Result<Motion> ParseTrc(std::string_view text, std::string_view source_name) {
  const std::vector<Line> lines = SplitLines(text);
  if (lines.empty() || Trim(SplitFields(lines[0].text)[0]) != "PathFileType") {
    return Status::InvalidArgument(Place(source_name, 1),
                                   "expected a first line starting with 'PathFileType'");
  }
  if (lines.size() < 2 || IsBlank(lines[1].text)) {
    return Status::InvalidArgument(Place(source_name, 2),
                                   "expected the header keys line "
                                   "(DataRate, CameraRate, NumFrames, ...)");
  }
  if (lines.size() < 3 || IsBlank(lines[2].text)) {
    return Status::InvalidArgument(Place(source_name, 3), "expected the header values line");
  }
  std::vector<std::string_view> keys = SplitFields(lines[1].text);
  std::vector<std::string_view> values = SplitFields(lines[2].text);
  while (!keys.empty() && Trim(keys.back()).empty()) keys.pop_back();
  while (!values.empty() && Trim(values.back()).empty()) values.pop_back();
  if (keys.size() != values.size()) {
    return Status::InvalidArgument(Place(source_name, 3),
                                   std::to_string(values.size()) + " header values for " +
                                       std::to_string(keys.size()) + " header keys");
  }
  double data_rate = 0;
  double camera_rate = 0;
  long long num_frames = -1;
  long long num_markers = -1;
  std::string units;
  for (size_t i = 0; i < keys.size(); ++i) {
    const std::string_view key = Trim(keys[i]);
    const std::string_view value = Trim(values[i]);
    const std::string column = "column " + std::to_string(i + 1) + ": ";
    if (key == "DataRate" || key == "CameraRate") {
      double rate = 0;
      if (!ParseNumber(value, &rate) || rate <= 0) {
        return Status::InvalidArgument(Place(source_name, 3), column + std::string(key) +
                                                                  " must be a positive number, "
                                                                  "found '" +
                                                                  std::string(value) + "'");
      }
      (key == "DataRate" ? data_rate : camera_rate) = rate;
    } else if (key == "NumFrames" || key == "NumMarkers") {
      long long count = 0;
      if (!ParseCount(value, &count)) {
        return Status::InvalidArgument(Place(source_name, 3),
                                       column + std::string(key) +
                                           " must be a non-negative integer, found '" +
                                           std::string(value) + "'");
      }
      (key == "NumFrames" ? num_frames : num_markers) = count;
    } else if (key == "Units") {
      units = std::string(value);
    }
  }
  const double frame_rate = data_rate > 0 ? data_rate : camera_rate;
  if (frame_rate <= 0) {
    return Status::InvalidArgument(Place(source_name, 2), "no DataRate or CameraRate key");
  }
  if (num_markers > kMaxMarkers) {
    return Status::InvalidArgument(
        Place(source_name, 3),
        "NumMarkers " + std::to_string(num_markers) + " exceeds " + std::to_string(kMaxMarkers));
  }
  if (lines.size() < 4 || Trim(SplitFields(lines[3].text)[0]) != "Frame#") {
    return Status::InvalidArgument(Place(source_name, 4),
                                   "expected the marker names line starting with 'Frame#'");
  }
  // Names: field 2 + 3k holds marker k's name (the two fields after it are empty).
  const std::vector<std::string_view> name_fields = SplitFields(lines[3].text);
  std::vector<std::string> raw_names;
  for (size_t f = 2; f < name_fields.size(); f += 3) raw_names.emplace_back(name_fields[f]);
  while (!raw_names.empty() && Trim(raw_names.back()).empty()) raw_names.pop_back();

  // Frame rows start after the coordinate names line (X1 Y1 Z1 ...) and blank lines.
  size_t first_row = 4;
  if (first_row < lines.size()) {
    const std::vector<std::string_view> f = SplitFields(lines[first_row].text);
    double unused = 0;
    if (f.size() < 1 || !ParseNumber(f[0], &unused)) ++first_row;
  }
  while (first_row < lines.size() && IsBlank(lines[first_row].text)) ++first_row;
  size_t end_row = lines.size();
  while (end_row > first_row && IsBlank(lines[end_row - 1].text)) --end_row;

  // Pass 1: the widest row.
  size_t markers = raw_names.size();
  for (size_t r = first_row; r < end_row; ++r) {
    std::vector<std::string_view> f = SplitFields(lines[r].text);
    while (f.size() > 2 && Trim(f.back()).empty()) f.pop_back();
    if (f.size() > 2) markers = std::max(markers, (f.size() - 2 + 2) / 3);
  }
  if (markers > static_cast<size_t>(kMaxMarkers)) {
    return Status::InvalidArgument(Place(source_name, 4),
                                   "more than " + std::to_string(kMaxMarkers) + " markers");
  }
  const long long rows = static_cast<long long>(end_row - first_row);
  if (rows == 0) {
    return Status::InvalidArgument(Place(source_name, static_cast<int>(lines.size()) + 1),
                                   "no frames");
  }
  if (num_frames >= 0 && rows != num_frames) {
    const int line =
        rows < num_frames ? lines[end_row - 1].number + 1 : lines[first_row + num_frames].number;
    return Status::InvalidArgument(
        Place(source_name, line),
        "expected " + std::to_string(num_frames) + " frames, found " + std::to_string(rows));
  }

  // Hostile input (one wide row, a million short ones) must not blow the pose matrix up:
  // at most kValuesPerByte values per byte of text (real files hold far fewer: Gait.trc 0.4).
  const double value_count = static_cast<double>(rows) * 3.0 * static_cast<double>(markers);
  if (value_count > kValuesPerByte * static_cast<double>(text.size()) + 1e6) {
    return Status::InvalidArgument(Place(source_name, 4),
                                   std::to_string(rows) + " frames x " + std::to_string(markers) +
                                       " markers is more than the text can sensibly hold");
  }
  raw_names.resize(markers);
  Motion motion;
  motion.source = std::string(source_name);
  motion.name = std::filesystem::path(std::string(source_name)).stem().string();
  motion.format = "trc";
  motion.frame_rate_hz = frame_rate;
  motion.frame_count = static_cast<int>(rows);
  for (std::string& name : UniqueMarkerNames(raw_names)) {
    Joint joint;
    joint.name = std::move(name);
    motion.skeleton.joints.push_back(std::move(joint));
  }
  if (!units.empty()) motion.labels["units"] = units;

  // Pass 2: the values.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  motion.positions.setConstant(motion.frame_count, static_cast<Eigen::Index>(3 * markers), nan);
  for (long long r = 0; r < rows; ++r) {
    const Line& line = lines[first_row + r];
    const std::vector<std::string_view> f = SplitFields(line.text);
    double frame_number = 0;
    if (!ParseNumber(f[0], &frame_number)) {
      return Status::InvalidArgument(
          Place(source_name, line.number),
          "column 1: malformed frame number '" + std::string(Trim(f[0])) + "'");
    }
    for (size_t m = 0; m < markers; ++m) {
      const size_t first = 2 + 3 * m;
      double xyz[3];
      int present = 0;
      for (int a = 0; a < 3; ++a) {
        const size_t c = first + a;
        if (c >= f.size() || Trim(f[c]).empty()) continue;
        if (!ParseNumber(f[c], &xyz[a])) {
          return Status::InvalidArgument(Place(source_name, line.number),
                                         "column " + std::to_string(c + 1) +
                                             ": malformed number '" + std::string(Trim(f[c])) +
                                             "'");
        }
        ++present;
      }
      if (present == 3) {
        for (int a = 0; a < 3; ++a) {
          motion.positions(r, static_cast<Eigen::Index>(3 * m + a)) = static_cast<float>(xyz[a]);
        }
      }
    }
  }
  return motion;
}

}  // namespace mocapdb
