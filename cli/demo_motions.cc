// Procedural demo motions: see demo_motions.h. Angles in degrees, lengths in centimetres, Y up,
// the body faces +Z. The joint rotation order is Z, X, Y as in many exported BVH files.
#include "cli/demo_motions.h"

#include <cmath>
#include <cstdio>
#include <numbers>
#include <random>

#include "importers/forward_kinematics.h"

namespace mocapdb::cli {
namespace {

constexpr double kFps = 30.0;

// Joint indices of the rig below.
enum J : int {
  kHips,
  kSpine,
  kChest,
  kNeck,
  kHead,
  kHeadEnd,
  kLShoulder,
  kLArm,
  kLForeArm,
  kLHand,
  kLHandEnd,
  kRShoulder,
  kRArm,
  kRForeArm,
  kRHand,
  kRHandEnd,
  kLUpLeg,
  kLLeg,
  kLFoot,
  kLToe,
  kLToeEnd,
  kRUpLeg,
  kRLeg,
  kRFoot,
  kRToe,
  kRToeEnd,
  kJointCount
};

Skeleton DemoSkeleton() {
  struct Def {
    const char* name;
    int parent;
    double x, y, z;
    bool end;
  };
  static const Def kDefs[kJointCount] = {
      {"Hips", -1, 0, 95, 0, false},
      {"Spine", kHips, 0, 10, 0, false},
      {"Chest", kSpine, 0, 15, 0, false},
      {"Neck", kChest, 0, 22, 0, false},
      {"Head", kNeck, 0, 8, 0, false},
      {"Head_End", kHead, 0, 16, 0, true},
      {"LeftShoulder", kChest, 4, 18, 0, false},
      {"LeftArm", kLShoulder, 14, 0, 0, false},
      {"LeftForeArm", kLArm, 28, 0, 0, false},
      {"LeftHand", kLForeArm, 25, 0, 0, false},
      {"LeftHand_End", kLHand, 10, 0, 0, true},
      {"RightShoulder", kChest, -4, 18, 0, false},
      {"RightArm", kRShoulder, -14, 0, 0, false},
      {"RightForeArm", kRArm, -28, 0, 0, false},
      {"RightHand", kRForeArm, -25, 0, 0, false},
      {"RightHand_End", kRHand, -10, 0, 0, true},
      {"LeftUpLeg", kHips, 9, 0, 0, false},
      {"LeftLeg", kLUpLeg, 0, -45, 0, false},
      {"LeftFoot", kLLeg, 0, -43, 0, false},
      {"LeftToe", kLFoot, 0, -5, 12, false},
      {"LeftToe_End", kLToe, 0, 0, 5, true},
      {"RightUpLeg", kHips, -9, 0, 0, false},
      {"RightLeg", kRUpLeg, 0, -45, 0, false},
      {"RightFoot", kRLeg, 0, -43, 0, false},
      {"RightToe", kRFoot, 0, -5, 12, false},
      {"RightToe_End", kRToe, 0, 0, 5, true},
  };
  Skeleton s;
  for (const Def& d : kDefs) {
    Joint j;
    j.name = d.name;
    j.parent = d.parent;
    j.offset = {d.x, d.y, d.z};
    j.end_site = d.end;
    if (!d.end) {
      if (d.parent < 0) {
        j.channels = {ChannelType::kXPosition, ChannelType::kYPosition, ChannelType::kZPosition};
      }
      j.channels.insert(j.channels.end(), {ChannelType::kZRotation, ChannelType::kXRotation,
                                           ChannelType::kYRotation});
    }
    s.joints.push_back(std::move(j));
  }
  return s;
}

// A pose: the root position and Z, X, Y angles of every joint.
struct Pose {
  double root[3] = {0, 95, 0};
  double rot[kJointCount][3] = {};  // Z, X, Y
  void Set(int joint, double z, double x, double y) {
    rot[joint][0] = z;
    rot[joint][1] = x;
    rot[joint][2] = y;
  }
};

// Arms hang down by default (the rest pose holds them sideways).
void RelaxedArms(Pose* p) {
  p->Set(kLArm, -75, 0, 0);
  p->Set(kRArm, 75, 0, 0);
}

// Phase `ph` in radians; `amp` scales every angle; `forward` the distance walked so far.
Pose Walk(double ph, double amp, double forward) {
  Pose p;
  RelaxedArms(&p);
  const double s = std::sin(ph);
  p.root[1] = 95 - 2.0 * amp * std::abs(std::cos(ph));
  p.root[2] = forward;
  p.Set(kLUpLeg, 0, -25 * amp * s, 0);
  p.Set(kRUpLeg, 0, 25 * amp * s, 0);
  p.Set(kLLeg, 0, 30 * amp * std::max(0.0, -std::cos(ph)), 0);
  p.Set(kRLeg, 0, 30 * amp * std::max(0.0, std::cos(ph)), 0);
  p.rot[kLArm][2] = 20 * amp * s;  // arms swing against the legs
  p.rot[kRArm][2] = 20 * amp * s;
  p.Set(kSpine, 0, 0, 6 * amp * s);
  return p;
}

Pose Wave(double ph, double amp) {
  Pose p;
  RelaxedArms(&p);
  p.Set(kRArm, -55, 0, -10);                              // right arm raised
  p.Set(kRForeArm, -40 + 35 * amp * std::sin(ph), 0, 0);  // forearm waves
  p.Set(kRHand, 15 * amp * std::sin(ph + 0.8), 0, 0);
  p.Set(kHead, 5 * amp * std::sin(ph), 0, 0);
  return p;
}

Pose Squat(double ph, double amp) {
  Pose p;
  RelaxedArms(&p);
  const double d = 0.5 * (1 - std::cos(ph)) * amp;  // 0 standing .. amp deepest
  p.root[1] = 95 - 30 * d;
  p.Set(kLUpLeg, 0, -70 * d, 0);
  p.Set(kRUpLeg, 0, -70 * d, 0);
  p.Set(kLLeg, 0, 100 * d, 0);
  p.Set(kRLeg, 0, 100 * d, 0);
  p.Set(kLFoot, 0, -30 * d, 0);
  p.Set(kRFoot, 0, -30 * d, 0);
  p.Set(kSpine, 0, 25 * d, 0);
  p.rot[kLArm][2] = -70 * d;  // arms forward for balance
  p.rot[kRArm][2] = 70 * d;
  return p;
}

Pose Punch(double ph, double amp) {
  Pose p;
  const double left = std::max(0.0, std::sin(ph)) * amp;
  const double right = std::max(0.0, -std::sin(ph)) * amp;
  p.Set(kLArm, -10, 0, -80 + 10 * left);
  p.Set(kRArm, 10, 0, 80 - 10 * right);
  p.Set(kLForeArm, 0, 0, -100 + 95 * std::min(1.0, left));
  p.Set(kRForeArm, 0, 0, 100 - 95 * std::min(1.0, right));
  p.Set(kSpine, 0, 0, 15 * (left - right));
  p.Set(kLUpLeg, 0, -10, 0);
  p.Set(kRUpLeg, 0, 5, 0);
  p.Set(kLLeg, 0, 15, 0);
  p.Set(kRLeg, 0, 10, 0);
  return p;
}

}  // namespace

const std::vector<std::string>& DemoContents() {
  static const std::vector<std::string> kContents = {"walk", "wave", "squat", "punch"};
  return kContents;
}

const std::vector<std::string>& DemoStyles() {
  static const std::vector<std::string> kStyles = {"normal", "fast", "big", "noisy"};
  return kStyles;
}

std::vector<DemoMotion> MakeDemoMotions(unsigned seed, int takes) {
  std::vector<DemoMotion> out;
  const Skeleton skeleton = DemoSkeleton();
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  for (const std::string& content : DemoContents()) {
    for (const std::string& style : DemoStyles()) {
      for (int take = 1; take <= takes; ++take) {
        double freq_hz = content == "walk" ? 0.9 : content == "squat" ? 0.45 : 1.2;
        double amp = 1.0;
        double noise_deg = 0.3;
        if (style == "fast") freq_hz *= 1.7;
        if (style == "big") amp = 1.45;
        if (style == "noisy") noise_deg = 4.0;
        freq_hz *= 0.95 + 0.1 * unit(rng);  // takes differ a little
        const double phase0 = 2 * std::numbers::pi * unit(rng);
        const int frames = static_cast<int>(kFps * (3.0 + unit(rng)));
        std::normal_distribution<double> noise(0.0, noise_deg);

        Motion m;
        char name[96];
        std::snprintf(name, sizeof(name), "demo_%s_%s_%03d", content.c_str(), style.c_str(), take);
        m.name = name;
        m.source = std::string(name) + ".bvh";
        m.format = "bvh";
        m.skeleton = skeleton;
        m.frame_rate_hz = kFps;
        m.frame_count = frames;
        const int channels = skeleton.channel_count();
        m.channels.reserve(static_cast<size_t>(frames) * channels);
        double forward = 0;
        const double stride_cm_per_cycle = 120 * amp;
        for (int f = 0; f < frames; ++f) {
          const double t = f / kFps;
          const double ph = phase0 + 2 * std::numbers::pi * freq_hz * t;
          forward = stride_cm_per_cycle * freq_hz * t;
          Pose p = content == "walk"    ? Walk(ph, amp, forward)
                   : content == "wave"  ? Wave(ph, amp)
                   : content == "squat" ? Squat(ph, amp)
                                        : Punch(ph, amp);
          for (int j = 0; j < kJointCount; ++j) {
            if (skeleton.joints[j].end_site) continue;
            if (j == kHips) {
              for (double v : p.root) m.channels.push_back(v);
            }
            for (double a : p.rot[j]) m.channels.push_back(a + noise(rng));
          }
        }
        m.positions = ComputeWorldPositions(m.skeleton, m.channels, frames);
        m.labels = {{"content", content}, {"style", style}};
        out.push_back({content, style, take, std::move(m)});
      }
    }
  }
  return out;
}

}  // namespace mocapdb::cli
