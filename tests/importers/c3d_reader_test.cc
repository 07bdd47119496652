// Tests for importers/c3d_reader.h: exact values on small C3D files built here in all three
// processor encodings (integer and float data, gaps, locked parameters, LABELS2, more than
// 65,535 frames, hostile counts), then the real samples of ../shared/data/samples/c3d: the six
// encodings of sample01 agree, sample02 and sample08 agree, sample13's faulty DATA_START is
// recovered from the header, others/ (empty, tiny, mocap36) and truncated copies.
#include "importers/c3d_reader.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/testing/shared_data.h"
#include "tests/testing/status_matchers.h"

namespace mocapdb {
namespace {

namespace fs = std::filesystem;
using testing::IsOk;
using testing::StatusIs;

const fs::path kC3dDir = fs::path(MOCAPDB_SHARED_DATA) / "samples/c3d/C3DSamples";

std::string Slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// Writes C3D files in one processor encoding: 84 Intel, 85 DEC, 86 MIPS.
class C3dWriter {
 public:
  explicit C3dWriter(int processor) : processor_(processor) {}

  std::string I16(int v) const {
    const auto u = static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
    std::string s(2, '\0');
    const char lo = static_cast<char>(u & 0xFF);
    const char hi = static_cast<char>(u >> 8);
    if (processor_ == 86) {
      s[0] = hi, s[1] = lo;
    } else {
      s[0] = lo, s[1] = hi;
    }
    return s;
  }
  std::string F32(float f) const {
    std::uint32_t u;
    if (processor_ == 85 && f != 0.0f) f *= 4.0f;  // VAX exponent bias is 2 higher
    std::memcpy(&u, &f, 4);
    std::string s(4, '\0');
    auto byte = [&](int k) { return static_cast<char>((u >> (8 * k)) & 0xFF); };
    if (processor_ == 84) {
      s = {byte(0), byte(1), byte(2), byte(3)};
    } else if (processor_ == 86) {
      s = {byte(3), byte(2), byte(1), byte(0)};
    } else {
      s = {byte(2), byte(3), byte(0), byte(1)};
    }
    return s;
  }

  // A parameter record; `data` already encoded. `next` 0 means "the size of this record".
  std::string Param(int group, const std::string& name, int type, std::vector<int> dims,
                    const std::string& data, bool locked = false) const {
    std::string r;
    r += static_cast<char>(locked ? -static_cast<int>(name.size()) : name.size());
    r += static_cast<char>(group);
    r += name;
    std::string body;
    body += static_cast<char>(type);
    body += static_cast<char>(dims.size());
    for (int d : dims) body += static_cast<char>(d);
    body += data;
    body += '\0';  // empty description
    r += I16(static_cast<int>(body.size()) + 2);
    return r + body;
  }
  std::string Group(int id, const std::string& name) const {
    std::string r;
    r += static_cast<char>(name.size());
    r += static_cast<char>(-id);
    r += name;
    r += I16(3);
    r += '\0';
    return r;
  }
  std::string Strings(const std::vector<std::string>& s, int length) const {
    std::string out;
    for (const std::string& x : s) out += x + std::string(length - x.size(), ' ');
    return out;
  }

  // header + parameters (block 2..) + data, with header fields as given.
  std::string File(int points, int analog, int first, int last, float scale, int data_block,
                   float rate, const std::string& records, const std::string& data) const {
    std::string header(512, '\0');
    auto put = [&](int word, const std::string& v) { header.replace(2 * (word - 1), v.size(), v); };
    header[0] = 2;
    header[1] = 0x50;
    put(2, I16(points));
    put(3, I16(analog));
    put(4, I16(first));
    put(5, I16(last));
    put(7, F32(scale));
    put(9, I16(data_block));
    put(11, F32(rate));
    std::string params;
    params += '\x01';
    params += '\x50';
    params += static_cast<char>(data_block - 2);
    params += static_cast<char>(processor_);
    params += records;
    params += std::string(2, '\0');  // end marker
    params.resize(static_cast<size_t>(data_block - 2) * 512, '\0');
    return header + params + data;
  }

 private:
  int processor_;
};

// Two points, two frames, integer data at scale 0.5, 2 analog values per frame; point 2 is
// invalid (residual -1) in frame 2.
std::string SmallIntegerFile(const C3dWriter& w) {
  std::string records = w.Group(1, "POINT") + w.Param(1, "USED", 2, {}, w.I16(2), /*locked=*/true) +
                        w.Param(1, "SCALE", 4, {}, w.F32(0.5f)) +
                        w.Param(1, "RATE", 4, {}, w.F32(120.0f)) +
                        w.Param(1, "LABELS", -1, {4, 2}, w.Strings({" LHE", ""}, 4)) +
                        w.Param(1, "UNITS", -1, {2}, "mm");
  std::string data;
  const int values[2][2][4] = {{{2, -4, 6, 0}, {10, 20, 30, 3}}, {{1, 3, 5, 0}, {7, 7, 7, -1}}};
  for (const auto& frame : values) {
    for (const auto& point : frame) {
      for (int v : point) data += w.I16(v);
    }
    data += w.I16(1234) + w.I16(-1234);  // analog
  }
  return w.File(2, 2, 1, 2, 0.5f, 3, 120.0f, records, data);
}

TEST(C3dReaderTest, SmallIntegerFileInEveryEncoding) {
  for (int processor : {84, 85, 86}) {
    SCOPED_TRACE(processor);
    const C3dWriter w(processor);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m, ParseC3d(SmallIntegerFile(w), "dir/small.c3d"));
    EXPECT_EQ(m.name, "small");
    EXPECT_EQ(m.source, "dir/small.c3d");
    EXPECT_EQ(m.format, "c3d");
    EXPECT_EQ(m.frame_rate_hz, 120.0);
    EXPECT_EQ(m.frame_count, 2);
    ASSERT_EQ(m.joint_count(), 2);
    EXPECT_EQ(m.skeleton.joints[0].name, "LHE");
    EXPECT_EQ(m.skeleton.joints[1].name, "marker_2");
    EXPECT_EQ(m.skeleton.joints[0].parent, -1);
    EXPECT_TRUE(m.skeleton.joints[0].channels.empty());
    EXPECT_TRUE(m.channels.empty());
    EXPECT_EQ(m.labels.at("units"), "mm");
    ASSERT_EQ(m.positions.cols(), 6);
    EXPECT_EQ(m.positions(0, 0), 1.0f);
    EXPECT_EQ(m.positions(0, 1), -2.0f);
    EXPECT_EQ(m.positions(0, 2), 3.0f);
    EXPECT_EQ(m.positions(0, 5), 15.0f);
    EXPECT_EQ(m.positions(1, 2), 2.5f);
    EXPECT_TRUE(std::isnan(m.positions(1, 3)));
    EXPECT_TRUE(std::isnan(m.positions(1, 4)));
    EXPECT_TRUE(std::isnan(m.positions(1, 5)));
  }
}

TEST(C3dReaderTest, FloatDataInEveryEncoding) {
  for (int processor : {84, 85, 86}) {
    SCOPED_TRACE(processor);
    const C3dWriter w(processor);
    const std::string records = w.Group(1, "POINT") + w.Param(1, "SCALE", 4, {}, w.F32(-0.1f));
    std::string data;
    for (float v : {1.25f, -1000.5f, 3.0e-3f, 2.0f, 0.0f, 0.0f, 0.0f, -1.0f}) data += w.F32(v);
    // Header only for points and rate: parameters POINT:USED/RATE missing.
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m,
                                 ParseC3d(w.File(2, 0, 1, 1, -0.1f, 3, 25.0f, records, data), "f"));
    EXPECT_EQ(m.frame_rate_hz, 25.0);
    ASSERT_EQ(m.joint_count(), 2);
    EXPECT_EQ(m.skeleton.joints[0].name, "marker_1");
    EXPECT_EQ(m.positions(0, 0), 1.25f);
    EXPECT_EQ(m.positions(0, 1), -1000.5f);
    EXPECT_EQ(m.positions(0, 2), 3.0e-3f);
    EXPECT_TRUE(std::isnan(m.positions(0, 3)));
    EXPECT_TRUE(m.labels.empty());
  }
}

TEST(C3dReaderTest, LabelsTwoAndDuplicates) {
  const C3dWriter w(84);
  const std::string records =
      w.Param(1, "USED", 2, {}, w.I16(3)) + w.Param(1, "LABELS", -1, {2, 2}, "A A ") +
      w.Param(1, "LABELS2", -1, {2, 1}, "B ") + w.Group(1, "POINT");  // group after its params
  const std::string data(3 * 4 * 2, '\0');
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m,
                               ParseC3d(w.File(3, 0, 1, 1, 1.0f, 3, 30.0f, records, data), "l"));
  ASSERT_EQ(m.joint_count(), 3);
  EXPECT_EQ(m.skeleton.joints[0].name, "A");
  EXPECT_EQ(m.skeleton.joints[1].name, "A_2");
  EXPECT_EQ(m.skeleton.joints[2].name, "B");
}

TEST(C3dReaderTest, MoreThan65535FramesFromTrialFields) {
  const C3dWriter w(84);
  constexpr int kFrames = 70000;
  // ACTUAL_START_FIELD 1, ACTUAL_END_FIELD 70000 = 4464 + 1 * 65536 (low word first).
  const std::string records =
      w.Group(1, "POINT") + w.Group(2, "TRIAL") +
      w.Param(2, "ACTUAL_START_FIELD", 2, {2}, w.I16(1) + w.I16(0)) +
      w.Param(2, "ACTUAL_END_FIELD", 2, {2}, w.I16(kFrames - 65536) + w.I16(1));
  std::string data;
  for (int f = 0; f < kFrames; ++f) data += w.I16(f % 1000) + w.I16(0) + w.I16(0) + w.I16(0);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      Motion m, ParseC3d(w.File(1, 0, 1, 65535, 1.0f, 3, 100.0f, records, data), "long"));
  EXPECT_EQ(m.frame_count, kFrames);
  EXPECT_EQ(m.positions(kFrames - 1, 0), static_cast<float>((kFrames - 1) % 1000));
}

TEST(C3dReaderTest, FrameCountParameters) {
  const C3dWriter w(86);
  std::string data;
  for (int f = 0; f < 3; ++f) data += w.I16(f) + w.I16(0) + w.I16(0) + w.I16(0);
  // POINT:LONG_FRAMES (float) 3 beats the header's 2.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      Motion m,
      ParseC3d(w.File(1, 0, 1, 2, 1.0f, 3, 30.0f,
                      w.Group(1, "POINT") + w.Param(1, "LONG_FRAMES", 4, {}, w.F32(3)), data),
               "lf"));
  EXPECT_EQ(m.frame_count, 3);
  EXPECT_EQ(m.positions(2, 0), 2.0f);
  // POINT:FRAMES 5 does not fit three frames of data: the header's 2 win.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      m, ParseC3d(w.File(1, 0, 1, 2, 1.0f, 3, 30.0f,
                         w.Group(1, "POINT") + w.Param(1, "FRAMES", 2, {}, w.I16(5)), data),
                  "pf"));
  EXPECT_EQ(m.frame_count, 2);
}

TEST(C3dReaderTest, HostileCountsAreBoundedErrors) {
  const C3dWriter w(84);
  const std::string data(16, '\0');
  // POINT:USED 65535 (stored as -1) with 16 bytes of data.
  EXPECT_THAT(ParseC3d(w.File(1, 0, 1, 1, 1.0f, 3, 30.0f,
                              w.Group(1, "POINT") + w.Param(1, "USED", 2, {}, w.I16(-1)), data),
                       "h.c3d"),
              StatusIs(StatusCode::kCorruption,
                       "h.c3d: byte 1024: frame 1 of 1 needs bytes 1024..525304, the file has "
                       "1040"));
  // A parameter claiming 255^7 elements.
  EXPECT_THAT(ParseC3d(w.File(1, 0, 1, 1, 1.0f, 3, 30.0f,
                              w.Group(1, "POINT") +
                                  w.Param(1, "HUGE", 4, {255, 255, 255, 255, 255, 255, 255}, ""),
                              data),
                       "h.c3d"),
              StatusIs(StatusCode::kCorruption, "h.c3d: byte 543: parameter HUGE data"));
  // Frames 65535 in the header, one frame of data.
  EXPECT_THAT(ParseC3d(w.File(1, 0, 1, 65535, 1.0f, 3, 30.0f, "", data), "h.c3d"),
              StatusIs(StatusCode::kCorruption, "h.c3d: byte 1040: frame 3 of 65535"));
  EXPECT_THAT(
      ParseC3d(w.File(1, 0, 5, 4, 1.0f, 3, 30.0f, "", data), "h.c3d"),
      StatusIs(StatusCode::kInvalidArgument, "h.c3d: byte 8: last frame 4 before first frame 5"));
  EXPECT_THAT(ParseC3d(w.File(1, 0, 1, 1, 1.0f, 3, 0.0f, "", data), "h.c3d"),
              StatusIs(StatusCode::kCorruption, "h.c3d: byte 20: no frame rate"));
  std::string bad_processor = w.File(1, 0, 1, 1, 1.0f, 3, 30.0f, "", data);
  bad_processor[512 + 3] = 83;
  EXPECT_THAT(ParseC3d(bad_processor, "h.c3d"),
              StatusIs(StatusCode::kCorruption, "h.c3d: byte 515: unknown processor type 83"));
  EXPECT_THAT(ParseC3d(w.File(0, 8, 1, 1, 1.0f, 3, 30.0f, "", data), "h.c3d"),
              StatusIs(StatusCode::kNotSupported,
                       "h.c3d: byte 2: no 3-D points (POINT:USED and header word 2 are 0)"));
  // Issue 24: a file of rotations only (the ROTATION group) is named as such, not analog-only.
  EXPECT_THAT(ParseC3d(w.File(0, 0, 1, 1, 1.0f, 3, 30.0f,
                              w.Group(1, "POINT") + w.Param(1, "USED", 2, {}, w.I16(0)) +
                                  w.Group(2, "ROTATION") + w.Param(2, "USED", 2, {}, w.I16(19)),
                              data),
                       "r.c3d"),
              StatusIs(StatusCode::kNotSupported,
                       "r.c3d: byte 2: no 3-D points, only rotations (ROTATION:USED = 19)"));
  std::string not_c3d(600, 'x');
  EXPECT_THAT(ParseC3d(not_c3d, "h.c3d"),
              StatusIs(StatusCode::kInvalidArgument, "h.c3d: byte 1: not a C3D file"));
}

// The largest frame-to-frame step of any marker visible in both frames (file units). Data read
// from a wrong offset or with a wrong frame size jumps by metres; real markers do not.
double LargestStep(const Motion& m) {
  double largest = 0;
  for (int f = 1; f < m.frame_count; ++f) {
    for (int j = 0; j < m.joint_count(); ++j) {
      const Eigen::Vector3f a = m.positions.row(f).segment<3>(3 * j).transpose();
      const Eigen::Vector3f b = m.positions.row(f - 1).segment<3>(3 * j).transpose();
      if (a.array().isNaN().any() || b.array().isNaN().any()) continue;
      largest = std::max(largest, static_cast<double>((a - b).norm()));
    }
  }
  return largest;
}

// sample01: one capture in six encodings.
TEST(C3dReaderTest, Sample01SixEncodingsAgree) {
  MOCAPDB_REQUIRE_SHARED_DATA(kC3dDir);
  const fs::path dir = kC3dDir / "c3d.org/sample01";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion ref, ParseC3d(Slurp(dir / "Eb015pi.c3d"), "Eb015pi.c3d"));
  EXPECT_EQ(ref.frame_count, 450);
  EXPECT_EQ(ref.frame_rate_hz, 50.0);
  ASSERT_EQ(ref.joint_count(), 26);
  EXPECT_EQ(ref.skeleton.joints[0].name, "RFT1");
  EXPECT_EQ(ref.skeleton.joints[25].name, "pv4");
  EXPECT_EQ(ref.labels.at("units"), "mm");
  const double scale = 0.0833333358168602;  // POINT:SCALE of the integer files
  const int gaps = static_cast<int>(ref.positions.array().isNaN().count());
  EXPECT_GT(gaps, 0);
  // Measured 73 mm at 50 Hz (a foot marker at 3.7 m/s): the frames are aligned.
  EXPECT_LT(LargestStep(ref), 100.0);
  for (const char* name : {"Eb015pr", "Eb015si", "Eb015sr", "Eb015vi", "Eb015vr"}) {
    SCOPED_TRACE(name);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m,
                                 ParseC3d(Slurp(dir / (std::string(name) + ".c3d")), name));
    EXPECT_EQ(m.frame_count, ref.frame_count);
    EXPECT_EQ(m.frame_rate_hz, ref.frame_rate_hz);
    ASSERT_EQ(m.joint_count(), ref.joint_count());
    for (int j = 0; j < m.joint_count(); ++j) {
      EXPECT_EQ(m.skeleton.joints[j].name, ref.skeleton.joints[j].name);
    }
    ASSERT_EQ(m.positions.cols(), ref.positions.cols());
    const bool integer = name[6] == 'i';
    double worst = 0;
    for (Eigen::Index k = 0; k < ref.positions.size(); ++k) {
      const float a = ref.positions.data()[k];
      const float b = m.positions.data()[k];
      ASSERT_EQ(std::isnan(a), std::isnan(b)) << "value " << k;
      if (!std::isnan(a)) worst = std::max(worst, std::abs(static_cast<double>(a) - b));
    }
    if (integer) {
      EXPECT_EQ(worst, 0.0);  // the same integers in another byte order
    } else {
      EXPECT_LE(worst, scale);  // rounding to the integer scale
    }
  }
}

TEST(C3dReaderTest, Sample02EncodingsAgree) {
  MOCAPDB_REQUIRE_SHARED_DATA(kC3dDir);
  const fs::path dir = kC3dDir / "c3d.org/sample02";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion ref, ParseC3d(Slurp(dir / "pc_real.c3d"), "pc_real.c3d"));
  EXPECT_EQ(ref.frame_count, 89);
  ASSERT_EQ(ref.joint_count(), 36);
  EXPECT_EQ(ref.skeleton.joints[35].name, "LFA3");
  const double int_scale = 0.28118187189102173;
  for (const char* name : {"pc_int", "Dec_real", "sgi_real"}) {
    SCOPED_TRACE(name);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m,
                                 ParseC3d(Slurp(dir / (std::string(name) + ".c3d")), name));
    EXPECT_EQ(m.frame_count, ref.frame_count);
    EXPECT_EQ(m.frame_rate_hz, ref.frame_rate_hz);
    ASSERT_EQ(m.joint_count(), ref.joint_count());
    for (int j = 0; j < m.joint_count(); ++j) {
      EXPECT_EQ(m.skeleton.joints[j].name, ref.skeleton.joints[j].name);
    }
    double worst = 0;
    for (Eigen::Index k = 0; k < ref.positions.size(); ++k) {
      const float a = ref.positions.data()[k];
      const float b = m.positions.data()[k];
      ASSERT_EQ(std::isnan(a), std::isnan(b)) << "value " << k;
      if (!std::isnan(a)) worst = std::max(worst, std::abs(static_cast<double>(a) - b));
    }
    EXPECT_LE(worst, std::string(name) == "pc_int" ? int_scale : 1e-3);
  }
}

TEST(C3dReaderTest, Sample08HeaderPointersFollowed) {
  MOCAPDB_REQUIRE_SHARED_DATA(kC3dDir);
  MOCAPDB_ASSERT_OK_AND_ASSIGN(
      Motion ref, ParseC3d(Slurp(kC3dDir / "c3d.org/sample01/Eb015pi.c3d"), "Eb015pi.c3d"));
  for (const char* name : {"TESTAPI", "TESTBPI"}) {
    SCOPED_TRACE(name);
    MOCAPDB_ASSERT_OK_AND_ASSIGN(
        Motion m,
        ParseC3d(Slurp(kC3dDir / "c3d.org/sample08" / (std::string(name) + ".c3d")), name));
    EXPECT_EQ(m.frame_count, 450);
    ASSERT_EQ(m.joint_count(), ref.joint_count());
    EXPECT_EQ(m.skeleton.joints[0].name, "RFT1");
    ASSERT_EQ(m.positions.size(), ref.positions.size());
    EXPECT_TRUE(((m.positions.array() == ref.positions.array()) ||
                 (m.positions.array().isNaN() && ref.positions.array().isNaN()))
                    .all());
  }
}

// Dance.c3d and golfswing.c3d store POINT:DATA_START 0: the header's block 8 is used.
TEST(C3dReaderTest, Sample13DataStartRecoveredFromHeader) {
  MOCAPDB_REQUIRE_SHARED_DATA(kC3dDir);
  const fs::path dir = kC3dDir / "c3d.org/sample13";
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion dance, ParseC3d(Slurp(dir / "Dance.c3d"), "Dance.c3d"));
  EXPECT_EQ(dance.frame_count, 499);
  EXPECT_EQ(dance.joint_count(), 40);
  EXPECT_NEAR(dance.frame_rate_hz, 65.0533, 1e-4);
  EXPECT_EQ(dance.skeleton.joints[0].name, "Channel101");
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion golf,
                               ParseC3d(Slurp(dir / "golfswing.c3d"), "golfswing.c3d"));
  EXPECT_EQ(golf.frame_count, 514);
  EXPECT_EQ(golf.joint_count(), 29);
  // Reading from block 1 (DATA_START 0) would decode the header as points: the recovered
  // data is finite and within a capture volume of a few metres (mm).
  EXPECT_LT(LargestStep(dance), 150.0);  // measured 119 mm at 65 Hz
  EXPECT_LT(LargestStep(golf), 300.0);   // measured 220 mm at 108 Hz: the club head
  for (const Motion* m : {&dance, &golf}) {
    EXPECT_FALSE(m->positions.array().isNaN().any());
    EXPECT_LT(m->positions.array().abs().maxCoeff(), 5000.0f);
    EXPECT_GT(m->positions.array().abs().maxCoeff(), 500.0f);
  }
}

TEST(C3dReaderTest, OthersEmptyCubeAndMissingDescriptionByte) {
  MOCAPDB_REQUIRE_SHARED_DATA(kC3dDir);
  const fs::path dir = kC3dDir / "others";
  EXPECT_THAT(ParseC3d(Slurp(dir / "Empty.c3d"), "Empty.c3d"),
              StatusIs(StatusCode::kCorruption,
                       "Empty.c3d: byte 0: file of 0 bytes is shorter than the 512-byte C3D "
                       "header"));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion cube, ParseC3d(Slurp(dir / "MyCube.c3d"), "MyCube.c3d"));
  EXPECT_EQ(cube.frame_count, 1);
  EXPECT_EQ(cube.joint_count(), 14);
  EXPECT_EQ(cube.skeleton.joints[0].name, "PBLeiden01_1");
  EXPECT_FALSE(cube.positions.array().isNaN().any());
  // mocap36.c3d: POINT:LABELS has no description-length byte; the record offsets still lead on.
  MOCAPDB_ASSERT_OK_AND_ASSIGN(Motion m36, ParseC3d(Slurp(dir / "mocap36.c3d"), "mocap36.c3d"));
  EXPECT_EQ(m36.frame_count, 1380);
  EXPECT_EQ(m36.frame_rate_hz, 100.0);
  ASSERT_EQ(m36.joint_count(), 36);
  EXPECT_EQ(m36.skeleton.joints[0].name, "Skeleton_Hip2");
  EXPECT_EQ(m36.skeleton.joints[35].name, "Skeleton_RFoot2");
  for (const Joint& j : m36.skeleton.joints)
    EXPECT_EQ(j.name.rfind("marker_", 0), std::string::npos);
  EXPECT_LT(LargestStep(m36), 100.0);  // measured 61 mm at 100 Hz
  const auto gaps = m36.positions.array().isNaN().count();
  EXPECT_GT(gaps, 0);
  EXPECT_LT(gaps, m36.positions.size() / 2);
}

TEST(C3dReaderTest, TruncatedCopiesAreCorruptionNamingFileAndByte) {
  MOCAPDB_REQUIRE_SHARED_DATA(kC3dDir);
  const std::string full = Slurp(kC3dDir / "c3d.org/sample01/Eb015pi.c3d");
  const fs::path tmp = fs::temp_directory_path() /
                       ("mocapdb_c3d_truncated_" +
                        std::to_string(::testing::UnitTest::GetInstance()->random_seed()));
  fs::create_directories(tmp);
  auto truncated = [&](size_t size) {
    const fs::path p = tmp / ("Eb015pi_" + std::to_string(size) + ".c3d");
    std::ofstream(p, std::ios::binary) << full.substr(0, size);
    return std::make_pair(p.string(), Slurp(p));
  };
  {
    // Data start 5120, 336 bytes per frame (26 points and 64 analog values, 2 bytes each).
    const auto [path, bytes] = truncated(100000);
    EXPECT_THAT(ParseC3d(bytes, path),
                StatusIs(StatusCode::kCorruption,
                         path + ": byte 99872: frame 283 of 450 needs bytes 99872..100208, the "
                                "file has 100000"));
  }
  {
    const auto [path, bytes] = truncated(300);
    EXPECT_THAT(ParseC3d(bytes, path),
                StatusIs(StatusCode::kCorruption, path + ": byte 300: file of 300 bytes"));
  }
  {
    const auto [path, bytes] = truncated(2000);  // inside the parameter section
    EXPECT_THAT(ParseC3d(bytes, path), StatusIs(StatusCode::kCorruption, path + ": byte "));
  }
  {
    const auto [path, bytes] = truncated(5120);  // parameters complete, no data
    EXPECT_THAT(ParseC3d(bytes, path),
                StatusIs(StatusCode::kCorruption, path + ": byte 5120: frame 1 of 450"));
  }
  fs::remove_all(tmp);
}

}  // namespace
}  // namespace mocapdb
