// The BVH reader: see bvh_reader.h. One forward pass: a small tokenizer for the hierarchy and
// the MOTION header, then a tight loop over the frame lines that parses numbers in place with
// std::from_chars. The hierarchy is parsed without recursion (an explicit stack of open
// joints), so a deeply nested hostile file cannot overflow the call stack.
#include "importers/bvh_reader.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <string>
#include <unordered_set>
#include <vector>

#include "importers/forward_kinematics.h"

namespace mocapdb {
namespace {

constexpr int kMaxChannelsPerJoint = 6;
constexpr int kMaxQuotedToken = 40;  // longer tokens are cut in messages

inline bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v';
}
inline bool IsBlank(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

bool EqualsIgnoreCase(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (size_t i = 0; i < a.size(); ++i) {
    char x = a[i], y = b[i];
    if (x >= 'A' && x <= 'Z') x = static_cast<char>(x - 'A' + 'a');
    if (y >= 'A' && y <= 'Z') y = static_cast<char>(y - 'A' + 'a');
    if (x != y) return false;
  }
  return true;
}

// Parses a whole token as a finite double ('+' allowed in front). False on anything else,
// including "nan", "inf" and values out of double range.
bool ParseFiniteDouble(std::string_view token, double* value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+' && begin + 1 != end && begin[1] != '-') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, *value);
  return ec == std::errc() && ptr == end && std::isfinite(*value);
}

bool ParseInt64(std::string_view token, std::int64_t* value) {
  const char* begin = token.data();
  const char* end = begin + token.size();
  if (begin != end && *begin == '+') ++begin;
  const auto [ptr, ec] = std::from_chars(begin, end, *value);
  return ec == std::errc() && ptr == end && begin != end;
}

bool ParseChannelName(std::string_view token, ChannelType* type) {
  static constexpr ChannelType kAll[] = {ChannelType::kXPosition, ChannelType::kYPosition,
                                         ChannelType::kZPosition, ChannelType::kXRotation,
                                         ChannelType::kYRotation, ChannelType::kZRotation};
  for (ChannelType t : kAll) {
    if (EqualsIgnoreCase(token, ChannelTypeName(t))) {
      *type = t;
      return true;
    }
  }
  return false;
}

struct Token {
  std::string_view text;  // empty at end of file
  int line = 1;
  bool eof() const { return text.empty(); }
};

// "'text'" (cut when long) or "end of file", for "expected X, found Y".
std::string Found(const Token& t) {
  if (t.eof()) return "end of file";
  std::string_view s = t.text;
  if (s.size() > kMaxQuotedToken) return "'" + std::string(s.substr(0, kMaxQuotedToken)) + "...'";
  return "'" + std::string(s) + "'";
}

// Whitespace-separated tokens; '{' and '}' are tokens of their own. Counts lines.
class Tokenizer {
 public:
  explicit Tokenizer(std::string_view text) : p_(text.data()), end_(text.data() + text.size()) {
    if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
        static_cast<unsigned char>(text[1]) == 0xBB &&
        static_cast<unsigned char>(text[2]) == 0xBF) {
      p_ += 3;  // UTF-8 byte order mark
    }
  }

  Token Next() {
    SkipSpace();
    Token t;
    if (p_ == end_) {
      t.line = last_token_line_;  // report the end of a file at its last line with content
      return t;
    }
    t.line = last_token_line_ = line_;
    const char* begin = p_;
    if (*p_ == '{' || *p_ == '}') {
      ++p_;
    } else {
      while (p_ != end_ && !IsSpace(*p_) && *p_ != '{' && *p_ != '}') ++p_;
    }
    t.text = std::string_view(begin, static_cast<size_t>(p_ - begin));
    return t;
  }

  Token Peek() {
    const char* saved_p = p_;
    const int saved_line = line_;
    const int saved_last = last_token_line_;
    Token t = Next();
    p_ = saved_p;
    line_ = saved_line;
    last_token_line_ = saved_last;
    return t;
  }

  // Skips blanks up to the end of the current line. False if something else is on it.
  bool RestOfLineIsBlank() {
    const char* q = p_;
    while (q != end_ && IsBlank(*q)) ++q;
    return q == end_ || *q == '\n';
  }

  const char* position() const { return p_; }
  const char* end() const { return end_; }
  int line() const { return line_; }

 private:
  void SkipSpace() {
    while (p_ != end_ && IsSpace(*p_)) {
      if (*p_ == '\n') ++line_;
      ++p_;
    }
  }

  const char* p_;
  const char* end_;
  int line_ = 1;
  int last_token_line_ = 1;
};

class BvhParser {
 public:
  BvhParser(std::string_view text, std::string_view source, const BvhParseOptions& options)
      : tok_(text), source_(source), options_(options) {}

  Result<Motion> Parse() {
    MOCAPDB_RETURN_IF_ERROR(ParseHierarchy());
    MOCAPDB_RETURN_IF_ERROR(ParseMotionHeader());
    MOCAPDB_RETURN_IF_ERROR(ParseFrames());
    NameEndSites();
    motion_.source = std::string(source_);
    motion_.name = std::filesystem::path(std::string(source_)).stem().string();
    motion_.format = "bvh";
    if (options_.compute_positions) {
      motion_.positions =
          ComputeWorldPositions(motion_.skeleton, motion_.channels, motion_.frame_count);
    }
    return std::move(motion_);
  }

 private:
  struct OpenJoint {
    int joint;
    int open_line;
    bool has_offset = false;
    bool has_channels = false;
  };

  Status Error(int line, std::string_view fault) const {
    return Status::InvalidArgument(std::string(source_) + ":" + std::to_string(line), fault);
  }

  std::string Describe(int joint) const {
    const Joint& j = motion_.skeleton.joints[joint];
    if (j.end_site) return "End Site of '" + motion_.skeleton.joints[j.parent].name + "'";
    return "joint '" + j.name + "'";
  }

  Status Expect(std::string_view keyword) {
    const Token t = tok_.Next();
    if (EqualsIgnoreCase(t.text, keyword)) return Status::Ok();
    return Error(t.line, "expected '" + std::string(keyword) + "', found " + Found(t));
  }

  Status ReadNumber(double* value) {
    const Token t = tok_.Next();
    if (!t.eof() && ParseFiniteDouble(t.text, value)) return Status::Ok();
    return Error(t.line, "expected a finite number, found " + Found(t));
  }

  // A joint name after ROOT/JOINT: a plain token, unique among named joints.
  Status AddNamedJoint(int parent) {
    const Token t = tok_.Next();
    if (t.eof() || t.text == "{" || t.text == "}") {
      return Error(t.line, "expected a joint name, found " + Found(t));
    }
    if (!names_.insert(t.text).second) {
      return Error(t.line, "duplicate joint name '" + std::string(t.text) + "'");
    }
    Joint joint;
    joint.name = std::string(t.text);
    joint.parent = parent;
    motion_.skeleton.joints.push_back(std::move(joint));
    return Status::Ok();
  }

  Status OpenBrace() {
    const int joint = motion_.skeleton.joint_count() - 1;
    const Token t = tok_.Next();
    if (t.text != "{") {
      return Error(t.line, "expected '{' after " + Describe(joint) + ", found " + Found(t));
    }
    open_.push_back(OpenJoint{joint, t.line});
    return Status::Ok();
  }

  Status ParseChannels(OpenJoint& open) {
    Joint& joint = motion_.skeleton.joints[open.joint];
    const Token count_token = tok_.Next();
    std::int64_t count = 0;
    if (count_token.eof() || !ParseInt64(count_token.text, &count)) {
      return Error(count_token.line, "expected a channel count, found " + Found(count_token));
    }
    if (count < 0 || count > kMaxChannelsPerJoint) {
      return Error(count_token.line,
                   "CHANNELS count must be 0 to 6, found " + std::string(count_token.text));
    }
    for (std::int64_t i = 0; i < count; ++i) {
      const Token t = tok_.Peek();
      ChannelType type;
      if (!t.eof() && ParseChannelName(t.text, &type)) {
        tok_.Next();
        if (std::find(joint.channels.begin(), joint.channels.end(), type) != joint.channels.end()) {
          return Error(t.line, "channel '" + std::string(ChannelTypeName(type)) +
                                   "' listed twice in " + Describe(open.joint));
        }
        joint.channels.push_back(type);
        continue;
      }
      if (LooksLikeStructure(t)) {
        return Error(count_token.line, "CHANNELS count is " + std::to_string(count) + " but " +
                                           std::to_string(i) + " channel names follow");
      }
      return Error(t.line, "unknown channel " + Found(t));
    }
    const Token after = tok_.Peek();
    ChannelType extra;
    if (!after.eof() && ParseChannelName(after.text, &extra)) {
      return Error(count_token.line,
                   "CHANNELS count is " + std::to_string(count) + " but more channel names follow");
    }
    open.has_channels = true;
    return Status::Ok();
  }

  static bool LooksLikeStructure(const Token& t) {
    if (t.eof() || t.text == "{" || t.text == "}") return true;
    for (std::string_view k : {"OFFSET", "CHANNELS", "JOINT", "End", "ROOT", "MOTION"}) {
      if (EqualsIgnoreCase(t.text, k)) return true;
    }
    return false;
  }

  Status ParseHierarchy() {
    MOCAPDB_RETURN_IF_ERROR(Expect("HIERARCHY"));
    MOCAPDB_RETURN_IF_ERROR(Expect("ROOT"));
    MOCAPDB_RETURN_IF_ERROR(AddNamedJoint(-1));
    MOCAPDB_RETURN_IF_ERROR(OpenBrace());
    while (!open_.empty()) {
      const Token t = tok_.Next();
      // A copy of the index: pushing a child may reallocate open_.
      const size_t top = open_.size() - 1;
      const int joint = open_[top].joint;
      const bool end_site = motion_.skeleton.joints[joint].end_site;
      if (t.eof()) {
        return Error(t.line, "unexpected end of file in " + Describe(joint) + " (opened at line " +
                                 std::to_string(open_[top].open_line) + "): expected '}'");
      }
      if (EqualsIgnoreCase(t.text, "OFFSET")) {
        if (open_[top].has_offset) return Error(t.line, Describe(joint) + " has a second OFFSET");
        std::array<double, 3>& offset = motion_.skeleton.joints[joint].offset;
        for (double& v : offset) MOCAPDB_RETURN_IF_ERROR(ReadNumber(&v));
        open_[top].has_offset = true;
      } else if (EqualsIgnoreCase(t.text, "CHANNELS")) {
        if (end_site) return Error(t.line, Describe(joint) + " cannot have CHANNELS");
        if (open_[top].has_channels) {
          return Error(t.line, Describe(joint) + " has a second CHANNELS");
        }
        MOCAPDB_RETURN_IF_ERROR(ParseChannels(open_[top]));
      } else if (EqualsIgnoreCase(t.text, "JOINT")) {
        if (end_site) return Error(t.line, Describe(joint) + " cannot have a JOINT");
        MOCAPDB_RETURN_IF_ERROR(AddNamedJoint(joint));
        MOCAPDB_RETURN_IF_ERROR(OpenBrace());
      } else if (EqualsIgnoreCase(t.text, "End")) {
        if (end_site) return Error(t.line, Describe(joint) + " cannot have an End Site");
        const Token site = tok_.Next();
        if (!EqualsIgnoreCase(site.text, "Site")) {
          return Error(site.line, "expected 'Site' after 'End', found " + Found(site));
        }
        Joint end;
        end.parent = joint;
        end.end_site = true;
        motion_.skeleton.joints.push_back(std::move(end));
        MOCAPDB_RETURN_IF_ERROR(OpenBrace());
      } else if (t.text == "}") {
        if (!open_[top].has_offset) return Error(t.line, Describe(joint) + " has no OFFSET");
        open_.pop_back();
      } else if (EqualsIgnoreCase(t.text, "MOTION")) {
        return Error(t.line, "missing '}' for " + Describe(joint) + " opened at line " +
                                 std::to_string(open_[top].open_line));
      } else {
        return Error(t.line, "expected OFFSET, CHANNELS, JOINT, End Site or '}' in " +
                                 Describe(joint) + ", found " + Found(t));
      }
    }
    const Token t = tok_.Peek();
    if (EqualsIgnoreCase(t.text, "ROOT")) {
      return Status::NotSupported(std::string(source_) + ":" + std::to_string(t.line),
                                  "several ROOTs are not supported");
    }
    if (t.text == "}") return Error(t.line, "unbalanced '}' after the ROOT joint's closing brace");
    if (motion_.skeleton.channel_count() == 0) {
      return Status::NotSupported(std::string(source_) + ":" + std::to_string(t.line),
                                  "the hierarchy has no channels");
    }
    return Status::Ok();
  }

  Status ParseMotionHeader() {
    MOCAPDB_RETURN_IF_ERROR(Expect("MOTION"));
    MOCAPDB_RETURN_IF_ERROR(Expect("Frames:"));
    const Token frames = tok_.Next();
    std::int64_t count = 0;
    if (frames.eof() || !ParseInt64(frames.text, &count)) {
      return Error(frames.line, "expected a frame count, found " + Found(frames));
    }
    if (count < 1)
      return Error(frames.line,
                   "expected at least 1 frame, found Frames: " + std::string(frames.text));
    if (count > INT32_MAX) {
      return Error(frames.line, "Frames: " + std::string(frames.text) + " is too large");
    }
    frames_claimed_ = static_cast<int>(count);
    const Token frame = tok_.Next();
    if (!EqualsIgnoreCase(frame.text, "Frame")) {
      return Error(frame.line, "expected 'Frame Time:', found " + Found(frame));
    }
    MOCAPDB_RETURN_IF_ERROR(Expect("Time:"));
    const Token time = tok_.Next();
    double frame_time_s = 0;
    if (time.eof() || !ParseFiniteDouble(time.text, &frame_time_s)) {
      return Error(time.line, "expected a Frame Time in seconds, found " + Found(time));
    }
    if (frame_time_s <= 0) {
      return Error(time.line, "Frame Time must be > 0, found " + std::string(time.text));
    }
    if (!tok_.RestOfLineIsBlank()) {
      const Token extra = tok_.Next();
      return Error(extra.line,
                   "expected the first frame on the line after Frame Time, found " + Found(extra));
    }
    double rate = 1.0 / frame_time_s;
    const double nearest = std::round(rate);
    if (nearest >= 1 && std::abs(rate - nearest) <= 1e-4 * rate) rate = nearest;
    motion_.frame_rate_hz = rate;
    last_line_ = time.line;
    return Status::Ok();
  }

  // The hot loop: one line of values per frame, blank lines between frames allowed.
  Status ParseFrames() {
    const size_t per_frame = static_cast<size_t>(motion_.skeleton.channel_count());
    const char* p = tok_.position();
    const char* const end = tok_.end();
    int line = tok_.line();
    // Never trust "Frames:" blindly: every value needs at least 2 bytes ("0 "), so the rest of
    // the text bounds how many values can follow.
    const size_t claimed = per_frame * static_cast<size_t>(frames_claimed_);
    const size_t possible = (static_cast<size_t>(end - p) + 1) / 2;
    std::vector<double>& values = motion_.channels;
    values.reserve(std::min(claimed, possible));

    for (int f = 0; f < frames_claimed_; ++f) {
      while (p != end && IsSpace(*p)) {
        if (*p == '\n') ++line;
        ++p;
      }
      if (p == end) {
        return Error(last_line_, "expected " + std::to_string(frames_claimed_) + " frames, found " +
                                     std::to_string(f));
      }
      size_t count = 0;
      while (true) {
        while (p != end && IsBlank(*p)) ++p;
        if (p == end || *p == '\n') break;
        const char* token_end = p;
        if (count == per_frame) {
          // Too many values: count the rest of the line for the message.
          size_t extra = 0;
          while (token_end != end && *token_end != '\n') {
            while (token_end != end && IsBlank(*token_end)) ++token_end;
            if (token_end == end || *token_end == '\n') break;
            ++extra;
            while (token_end != end && !IsSpace(*token_end)) ++token_end;
          }
          return FrameSizeError(line, f, count + extra, per_frame);
        }
        const char* number = p;
        if (*number == '+' && number + 1 != end && number[1] != '-') ++number;
        double v;
        const auto [ptr, ec] = std::from_chars(number, end, v);
        if (ec != std::errc() || (ptr != end && !IsSpace(*ptr)) || !std::isfinite(v)) {
          while (token_end != end && !IsSpace(*token_end)) ++token_end;
          Token bad;
          bad.text = std::string_view(p, static_cast<size_t>(token_end - p));
          return Error(line, "frame " + std::to_string(f) + ": expected a finite number, found " +
                                 Found(bad));
        }
        values.push_back(v);
        ++count;
        p = ptr;
      }
      if (count != per_frame) return FrameSizeError(line, f, count, per_frame);
      last_line_ = line;
    }
    while (p != end && IsSpace(*p)) {
      if (*p == '\n') ++line;
      ++p;
    }
    if (p != end) {
      return Error(line, "expected " + std::to_string(frames_claimed_) +
                             " frames, found more data after the last one");
    }
    motion_.frame_count = frames_claimed_;
    return Status::Ok();
  }

  Status FrameSizeError(int line, int frame, size_t found, size_t expected) const {
    return Error(line, "frame " + std::to_string(frame) + " has " + std::to_string(found) +
                           " values, expected " + std::to_string(expected));
  }

  // End Sites get "<parent>_End", or "<parent>_End_2", ... when that name is taken.
  void NameEndSites() {
    std::unordered_set<std::string> taken;
    for (const Joint& j : motion_.skeleton.joints) {
      if (!j.end_site) taken.insert(j.name);
    }
    for (Joint& j : motion_.skeleton.joints) {
      if (!j.end_site) continue;
      const std::string base = motion_.skeleton.joints[j.parent].name + "_End";
      std::string name = base;
      for (int k = 2; taken.count(name) != 0; ++k) name = base + "_" + std::to_string(k);
      taken.insert(name);
      j.name = std::move(name);
    }
  }

  Tokenizer tok_;
  std::string_view source_;
  BvhParseOptions options_;
  Motion motion_;
  std::vector<OpenJoint> open_;
  std::unordered_set<std::string_view> names_;  // views into the text, which outlives parsing
  int frames_claimed_ = 0;
  int last_line_ = 1;
};

}  // namespace

Result<Motion> ParseBvh(std::string_view text, std::string_view source_name) {
  return ParseBvh(text, source_name, BvhParseOptions{});
}

Result<Motion> ParseBvh(std::string_view text, std::string_view source_name,
                        const BvhParseOptions& options) {
  BvhParser parser(text, source_name, options);
  return parser.Parse();
}

}  // namespace mocapdb
