// File: bench/search/perturb.h
//
// Realistic, seeded perturbations of real BVH clips, for benchmarks that need archives far larger
// than the 174 Bandai Namco files (bench/search/growing_archive_bench.cc). A perturbed copy keeps its
// source's labels and skeleton and is made in CHANNEL space, then its joint world positions are
// recomputed by forward kinematics, so channels and positions stay consistent (Archive::Put
// stores both). The perturbations, in this order:
//   - trimming: drop up to trim_max of the frames at either end (independently);
//   - speed change: resample by a factor drawn log-uniformly in [speed_min, speed_max];
//   - time warping: a smooth monotone warp of the frame index, x -> x + A L/(2 pi k)
//     sin(2 pi k x / L) over the trimmed length L (k = 1 or 2, |A| <= warp_max < 1, so the
//     derivative 1 + A cos(.) stays positive and both ends stay fixed);
//   - rotation about the vertical axis (Y up): yaw added to the ROOT joint's Yrotation channel;
//   - noise: Gaussian jitter (sigma noise_cm, file units = cm) of every non-root joint's local
//     translation channels, frame by frame; it reaches world positions through the chain.
// Channels are interpolated linearly between neighbouring frames, rotations along the shorter
// way round (a jump across +-180 degrees is unwrapped first).
//
// The yaw relies on the Bandai Namco layout: the ROOT (joint_Root) has a Yrotation channel, and
// its position and other rotation channels are zero in every frame (checked; else the copy is
// made without yaw and `yaw_applied` says so), so R_root = R_y(yaw) turns the whole body about
// the vertical axis through the origin.
//
// Determinism: Rng below is std::mt19937_64 (its output is fixed by the standard) with our own
// uniform and Box-Muller normal draws (std::*_distribution are implementation-defined), so a
// seed gives the same copy on every platform. Stateless; every function is thread-safe.
#ifndef MOCAPDB_BENCH_SEARCH_PERTURB_H_
#define MOCAPDB_BENCH_SEARCH_PERTURB_H_

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "importers/forward_kinematics.h"
#include "model/motion.h"

namespace mocapdb::bench {

// Portable random draws from a 64-bit Mersenne Twister.
class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed) {}
  // Uniform in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  // Uniform in [lo, hi).
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), n >= 1 (modulo bias below 2^-40 for n < 2^24).
  int Below(int n) { return static_cast<int>(engine_() % static_cast<uint64_t>(n)); }
  // Standard normal (Box-Muller, one of the pair).
  double Normal() {
    const double u = 1.0 - Uniform();  // (0, 1]
    return std::sqrt(-2.0 * std::log(u)) * std::cos(2.0 * M_PI * Uniform());
  }

 private:
  std::mt19937_64 engine_;
};

// A seed for item `index` of stream `stream` (SplitMix64 finaliser): distinct streams (archive
// copies, queries, long motions) never share seeds for the indices a bench uses.
inline uint64_t SeedFor(uint64_t stream, uint64_t index) {
  uint64_t z = stream * 0x9E3779B97F4A7C15ull + index + 0x632BE59BD9B4E019ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// Perturbation ranges. Defaults: the brief of issue 4 (speed 0.8-1.25, trimming up to 15 %),
// a gentle warp, sub-centimetre jitter and a +-30 degree turn (studio captures face one way
// within a few tens of degrees; the default configuration does not face-normalise).
struct PerturbOptions {
  double speed_min = 0.8;  // resampling factor range (> 1 = faster = fewer frames)
  double speed_max = 1.25;
  double trim_max = 0.15;   // fraction dropped at each end, drawn in [0, trim_max]
  double warp_max = 0.3;    // |A| of the time warp, < 1
  double noise_cm = 0.3;    // sigma of the local translation jitter, file units
  double yaw_max_deg = 30;  // yaw drawn in [-yaw_max_deg, yaw_max_deg]
  int min_frames = 8;       // a copy keeps at least this many frames (if the source has them)
};

struct Perturbed {
  Motion motion;     // channels and positions consistent, labels and skeleton kept
  double speed = 1;  // drawn factors, for reports
  double yaw_deg = 0;
  bool yaw_applied = false;    // false when the root layout does not allow the yaw (see file)
  int first_source_frame = 0;  // the trimmed range of the source
  int last_source_frame = 0;
};

namespace internal {

// Index of a joint's channel of `type`, or -1.
inline int ChannelIndex(const Skeleton& skeleton, int joint, ChannelType type) {
  const auto& channels = skeleton.joints[joint].channels;
  for (size_t c = 0; c < channels.size(); ++c) {
    if (channels[c] == type) return skeleton.channel_offset(joint) + static_cast<int>(c);
  }
  return -1;
}

// True when the root's channels other than Yrotation are zero in every frame and it has one.
inline bool RootAllowsYaw(const Motion& m) {
  if (m.skeleton.joints.empty()) return false;
  if (ChannelIndex(m.skeleton, 0, ChannelType::kYRotation) < 0) return false;
  const int per_frame = m.skeleton.channel_count();
  const int first = m.skeleton.channel_offset(0);
  const auto& channels = m.skeleton.joints[0].channels;
  for (int f = 0; f < m.frame_count; ++f) {
    for (size_t c = 0; c < channels.size(); ++c) {
      if (channels[c] == ChannelType::kYRotation) continue;
      const double v = m.channels[static_cast<size_t>(f) * per_frame + first + c];
      if (std::abs(v) > 1e-6) return false;
    }
  }
  return true;
}

// Whether channel `c` of a frame is a rotation (degrees, wraps at 360).
inline std::vector<char> RotationMask(const Skeleton& skeleton) {
  std::vector<char> mask;
  for (const Joint& joint : skeleton.joints) {
    for (ChannelType t : joint.channels) mask.push_back(IsPosition(t) ? 0 : 1);
  }
  return mask;
}

}  // namespace internal

// A perturbed copy of `source` (a channel-based motion with frame_count >= 2 and channels of
// frame_count x channel_count values), drawn from `seed` with `options`; its name is
// source.name + "~" + tag, its source path empty (so Archive::Put never treats two copies as
// one file), format and labels kept. The same (source, options, seed) always gives the same
// copy. Cost: O(frames x channels) plus forward kinematics.
inline Perturbed PerturbClip(const Motion& source, const PerturbOptions& options, uint64_t seed,
                             const std::string& tag) {
  Rng rng(seed);
  const int n = source.frame_count;
  const int per_frame = source.skeleton.channel_count();
  const int keep_floor = std::min(n, options.min_frames);
  int first = static_cast<int>(rng.Uniform(0, options.trim_max) * n);
  int last = n - 1 - static_cast<int>(rng.Uniform(0, options.trim_max) * n);
  if (last - first + 1 < keep_floor) {
    first = 0;
    last = n - 1;
  }
  const double speed =
      std::exp(rng.Uniform(std::log(options.speed_min), std::log(options.speed_max)));
  const double amplitude = rng.Uniform(-options.warp_max, options.warp_max);
  const int waves = rng.Uniform() < 0.5 ? 1 : 2;
  const double yaw = rng.Uniform(-options.yaw_max_deg, options.yaw_max_deg);

  const double length = last - first;
  const int out_frames = std::max(keep_floor, static_cast<int>(length / speed) + 1);
  const double step = out_frames > 1 ? std::min(speed, length / (out_frames - 1)) : 0;
  const std::vector<char> rotation = internal::RotationMask(source.skeleton);

  Perturbed out;
  out.speed = speed;
  out.first_source_frame = first;
  out.last_source_frame = last;
  Motion& m = out.motion;
  m.name = source.name + "~" + tag;
  m.format = source.format;
  m.skeleton = source.skeleton;
  m.frame_rate_hz = source.frame_rate_hz;
  m.frame_count = out_frames;
  m.labels = source.labels;
  m.channels.assign(static_cast<size_t>(out_frames) * per_frame, 0.0);
  for (int f = 0; f < out_frames; ++f) {
    const double x = f * step;
    const double warped = length > 0 ? x + amplitude * length / (2 * M_PI * waves) *
                                               std::sin(2 * M_PI * waves * x / length)
                                     : 0;
    const double t =
        std::clamp(first + warped, static_cast<double>(first), static_cast<double>(last));
    const int i0 = static_cast<int>(t);
    const int i1 = std::min(last, i0 + 1);
    const double w = t - i0;
    const double* a = &source.channels[static_cast<size_t>(i0) * per_frame];
    const double* b = &source.channels[static_cast<size_t>(i1) * per_frame];
    double* o = &m.channels[static_cast<size_t>(f) * per_frame];
    for (int c = 0; c < per_frame; ++c) {
      double d = b[c] - a[c];
      if (rotation[c]) d = std::remainder(d, 360.0);  // the shorter way round
      o[c] = a[c] + w * d;
    }
  }
  out.yaw_applied = internal::RootAllowsYaw(source);
  if (out.yaw_applied) {
    out.yaw_deg = yaw;
    const int yc = internal::ChannelIndex(m.skeleton, 0, ChannelType::kYRotation);
    for (int f = 0; f < out_frames; ++f) m.channels[static_cast<size_t>(f) * per_frame + yc] += yaw;
  }
  if (options.noise_cm > 0) {
    for (int j = 1; j < m.skeleton.joint_count(); ++j) {
      const auto& channels = m.skeleton.joints[j].channels;
      const int base = m.skeleton.channel_offset(j);
      for (size_t c = 0; c < channels.size(); ++c) {
        if (!IsPosition(channels[c])) continue;
        for (int f = 0; f < out_frames; ++f) {
          m.channels[static_cast<size_t>(f) * per_frame + base + c] +=
              options.noise_cm * rng.Normal();
        }
      }
    }
  }
  m.positions = ComputeWorldPositions(m.skeleton, m.channels, out_frames);
  return out;
}

// One piece of a concatenation: where it sits and where it came from.
struct Piece {
  int first_frame = 0;  // in the concatenation, inclusive
  int last_frame = 0;
  int source_clip = 0;  // caller's index of the source clip
};

// Appends `next` (same skeleton as `*long_motion`) to `*long_motion`, moving next's pelvis
// (`pelvis`, a child of the root carrying the trajectory: Bandai's Hips) on the ground plane so
// it starts where the previous frames ended, in world coordinates (the root's yaw, if any, is
// undone for the local shift). Positions are recomputed by forward kinematics for the appended
// frames only. An empty *long_motion simply takes `next`. Returns the appended frame range.
// REQUIRES: equal skeletons; pelvis has X and Z position channels. Cost: O(next's frames x
// channels).
inline Piece AppendClip(Motion* long_motion, const Motion& next, int pelvis, int source_clip) {
  Piece piece;
  piece.source_clip = source_clip;
  piece.first_frame = long_motion->frame_count;
  const int per_frame = next.skeleton.channel_count();
  std::vector<double> channels = next.channels;
  if (long_motion->frame_count > 0) {
    const int last = long_motion->frame_count - 1;
    const double dx = long_motion->positions(last, 3 * pelvis) - next.positions(0, 3 * pelvis);
    const double dz =
        long_motion->positions(last, 3 * pelvis + 2) - next.positions(0, 3 * pelvis + 2);
    const int xc = internal::ChannelIndex(next.skeleton, pelvis, ChannelType::kXPosition);
    const int zc = internal::ChannelIndex(next.skeleton, pelvis, ChannelType::kZPosition);
    const int yc = internal::ChannelIndex(next.skeleton, 0, ChannelType::kYRotation);
    for (int f = 0; f < next.frame_count; ++f) {
      double* row = &channels[static_cast<size_t>(f) * per_frame];
      // World = R_y(yaw) local, so the local shift is R_y(-yaw) (dx, dz).
      const double yaw = yc >= 0 ? row[yc] * M_PI / 180 : 0;
      const double c = std::cos(yaw), s = std::sin(yaw);
      row[xc] += c * dx - s * dz;
      row[zc] += s * dx + c * dz;
    }
  }
  const PoseMatrix positions = ComputeWorldPositions(next.skeleton, channels, next.frame_count);
  if (long_motion->frame_count == 0) {
    const std::string name = long_motion->name;
    *long_motion = next;
    if (!name.empty()) long_motion->name = name;
    long_motion->channels = std::move(channels);
    long_motion->positions = positions;
  } else {
    long_motion->channels.insert(long_motion->channels.end(), channels.begin(), channels.end());
    PoseMatrix joined(long_motion->frame_count + next.frame_count, positions.cols());
    joined.topRows(long_motion->frame_count) = long_motion->positions;
    joined.bottomRows(next.frame_count) = positions;
    long_motion->positions = std::move(joined);
    long_motion->frame_count += next.frame_count;
  }
  piece.last_frame = long_motion->frame_count - 1;
  return piece;
}

}  // namespace mocapdb::bench

#endif  // MOCAPDB_BENCH_SEARCH_PERTURB_H_
