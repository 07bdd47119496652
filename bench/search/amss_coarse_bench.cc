// File: bench/search/amss_coarse_bench.cc
//
// Which coarse filter predicts AMSS? An in-memory experiment (no archive): perturbed copies of
// the 174 Bandai Namco clips (bench/search/perturb.h, the growing-archive bench's seed streams)
// prepared with the archive's default configuration, held-out perturbed queries, the exhaustive
// exact AMSS top 10 of each by brute force (the baseline, same process), and the recall@10 of
// the candidate sets that each design chooses at equal candidate counts (100 ... 2,500):
//   pose-paa          the stored summary (PAA of the prepared poses): what the index holds;
//   dir-paa hH SS     PAA (S segments) of the unit differences over H frames, by L2 distance
//                     and by inner product;
//   mu / <C, C>       alignment-free direction moments (mean cosine, mean cos^2 over all pairs);
//   band estimate     engine/amss_band.h: unit differences on r principal axes, the AMSS DP in
//                     a band (the design the search uses, r = 8, band 0.1), with its time per
//                     query beside the exact scorer's on one thread;
// and on request (flags): --projected (the exact DP on projected directions, every cell),
// --blocks (differences averaged over blocks of r frames), --landmarks (AMSS scores against
// reference motions as an embedding, and "hub" scores), --two-stage (the pose PAA's best N1,
// then AMSS on every r-th difference, or with --thin on every r-th pose), --diag (the exact top
// 15 of six queries with their source clip, speed and length; all-pairs cosine statistics).
// Distances are brute force (a FLANN index over the same vectors only approximates them).
// Figures only.
//
// Usage: amss_coarse_bench [--copies=3000] [--queries=30] [--seed=1] [--diag] [--projected]
//          [--blocks] [--landmarks] [--two-stage] [--thin]
#include <time.h>

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <numeric>
#include <string>
#include <thread>
#include <vector>

#include "bench/search/bandai_clips.h"
#include "bench/search/perturb.h"
#include "engine/amss_band.h"
#include "engine/batch.h"
#include "engine/prepare.h"
#include "engine/scorer.h"
#include "engine/summary.h"
#include "importers/labels.h"
#include "importers/motion_files.h"
#include "search/configuration.h"

namespace {

using namespace mocapdb;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr uint64_t kArchiveStream = 1;  // as growing_archive_bench
constexpr uint64_t kQueryStream = 2;
constexpr int kTopK = 10;

// The slower or superseded designs run on request only.
struct Flags {
  bool diag = false;       // the exact top 15 of 6 queries, all-pairs cosine statistics
  bool projected = false;  // exact AMSS DP on 3 / 6 / 12 principal axes, every cell
  bool blocks = false;     // block-averaged AMSS
  bool landmarks = false;  // AMSS scores against 16 / 64 reference motions
  bool two_stage = false;  // pose PAA, then AMSS on sampled differences (or --thin poses)
  bool thin = false;
};

double Ms(Clock::time_point a) {
  return std::chrono::duration<double, std::milli>(Clock::now() - a).count();
}

// Unit differences over `h` rows as a sequence (rows k: v_{k+h} - v_k normalised; zero stays).
engine::FeatureSequence UnitDifferences(const engine::FeatureSequence& poses, int h) {
  const Eigen::Index n = std::max<Eigen::Index>(poses.length() - h, 1);
  engine::FeatureMatrix d(n, poses.dims());
  d.setZero();
  for (Eigen::Index k = 0; k + h < poses.length(); ++k) {
    d.row(k) = poses.features.row(k + h) - poses.features.row(k);
    const float norm = d.row(k).norm();
    if (norm > 0) d.row(k) /= norm;
  }
  return engine::MakeSequence(std::move(d), poses.frame_rate_hz);
}

// Every r-th row of `poses` (the last row kept), as the cheap AMSS's input.
engine::FeatureSequence Thinned(const engine::FeatureSequence& poses, int r) {
  std::vector<Eigen::Index> rows;
  for (Eigen::Index i = 0; i < poses.length(); i += r) rows.push_back(i);
  if (rows.back() != poses.length() - 1) rows.push_back(poses.length() - 1);
  engine::FeatureMatrix m(static_cast<Eigen::Index>(rows.size()), poses.dims());
  for (size_t i = 0; i < rows.size(); ++i)
    m.row(static_cast<Eigen::Index>(i)) = poses.features.row(rows[i]);
  return engine::MakeSequence(std::move(m), poses.frame_rate_hz / r);
}

// A sequence whose consecutive differences are every r-th one-frame difference of `poses`
// (v_{rk+1} - v_{rk}), as a running sum: AMSS on it scores the sampled differences, keeping
// their per-frame noise, at about 1/r^2 of the cells.
engine::FeatureSequence SampledDifferences(const engine::FeatureSequence& poses, int r) {
  std::vector<Eigen::Index> starts;
  for (Eigen::Index i = 0; i + 1 < poses.length(); i += r) starts.push_back(i);
  engine::FeatureMatrix m(static_cast<Eigen::Index>(starts.size()) + 1, poses.dims());
  m.row(0).setZero();
  for (size_t k = 0; k < starts.size(); ++k) {
    const Eigen::Index i = starts[k];
    m.row(static_cast<Eigen::Index>(k) + 1) =
        m.row(static_cast<Eigen::Index>(k)) + poses.features.row(i + 1) - poses.features.row(i);
  }
  return engine::MakeSequence(std::move(m), poses.frame_rate_hz / r);
}

// Indices of the `n` smallest of `d`, nearest first (ties by index).
std::vector<int> Nearest(const std::vector<float>& d, int n) {
  std::vector<int> order(d.size());
  std::iota(order.begin(), order.end(), 0);
  n = std::min<int>(n, static_cast<int>(order.size()));
  std::partial_sort(order.begin(), order.begin() + n, order.end(),
                    [&](int a, int b) { return d[a] != d[b] ? d[a] < d[b] : a < b; });
  order.resize(n);
  return order;
}

std::vector<float> Distances(const Eigen::MatrixXf& points, const Eigen::VectorXf& q) {
  std::vector<float> d(points.rows());
  for (Eigen::Index i = 0; i < points.rows(); ++i)
    d[i] = (points.row(i).transpose() - q).squaredNorm();
  return d;
}

double Recall(const std::vector<int>& truth, const std::vector<int>& got) {
  int hit = 0;
  for (int t : truth) hit += std::count(got.begin(), got.end(), t) > 0 ? 1 : 0;
  return truth.empty() ? 1.0 : static_cast<double>(hit) / truth.size();
}

}  // namespace

int main(int argc, char** argv) {
  std::setvbuf(stdout, nullptr, _IOLBF, 0);
  int copies = 3000, n_queries = 30;
  uint64_t seed = 1;
  Flags flags;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    flags.diag |= a == "--diag";
    flags.projected |= a == "--projected";
    flags.blocks |= a == "--blocks";
    flags.landmarks |= a == "--landmarks";
    flags.two_stage |= a == "--two-stage";
    flags.thin |= a == "--thin";
    if (a.rfind("--copies=", 0) == 0) copies = std::atoi(a.c_str() + 9);
    if (a.rfind("--queries=", 0) == 0) n_queries = std::atoi(a.c_str() + 10);
    if (a.rfind("--seed=", 0) == 0) seed = std::strtoull(a.c_str() + 7, nullptr, 10);
  }
  const auto bandai = bench::ReadBandaiClips();
  if (!bandai) return 0;
  std::vector<Motion> clips;
  for (const bench::BandaiClip& clip : *bandai) clips.push_back(clip.motion);
  const search::SearchConfig config = search::DefaultSearchConfig();
  const int n_clips = static_cast<int>(clips.size());
  const bench::PerturbOptions perturb;
  auto prepare = [&](const Motion& m) {
    return *engine::Prepare(m, search::PreparationFor(m.skeleton, config.prepare).options);
  };
  auto t0 = Clock::now();
  std::vector<engine::Prepared> archive(copies);
  std::vector<double> speeds(copies);
  {
    const int threads = 2;
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      pool.emplace_back([&, t] {
        for (int i = t; i < copies; i += threads) {
          const bench::Perturbed c = bench::PerturbClip(
              clips[i % n_clips], perturb, bench::SeedFor(kArchiveStream ^ (seed << 8), i),
              std::to_string(i));
          speeds[i] = c.speed;
          archive[i] = prepare(c.motion);
        }
      });
    }
    for (auto& t : pool) t.join();
  }
  std::vector<engine::Prepared> queries;
  std::vector<int> query_clips;
  for (int q = 0; q < n_queries; ++q) {
    bench::Rng pick(bench::SeedFor(kQueryStream ^ (seed << 8), q));
    const int clip = pick.Below(n_clips);
    query_clips.push_back(clip);
    queries.push_back(
        prepare(bench::PerturbClip(clips[clip], perturb,
                                   bench::SeedFor(kQueryStream ^ (seed << 8), 1000000 + q), "q")
                    .motion));
  }
  std::printf("%d copies, %d queries prepared in %.1f s; pose dims %d\n", copies, n_queries,
              Ms(t0) / 1e3, archive[0].poses.dims());

  {
    // Where the difference vectors' length comes from: pose columns against the 3 trailing
    // (root trajectory) columns.
    double pose_part = 0, tail_part = 0;
    const int dims = archive[0].poses.dims();
    for (int i = 0; i < std::min(copies, 200); ++i) {
      const auto& f = archive[i].poses.features;
      const Eigen::MatrixXf d = f.bottomRows(f.rows() - 1) - f.topRows(f.rows() - 1);
      pose_part += d.leftCols(dims - 3).rowwise().squaredNorm().mean();
      tail_part += d.rightCols(3).rowwise().squaredNorm().mean();
    }
    std::printf("mean squared difference: pose columns %.3g, last 3 columns %.3g\n",
                pose_part / 200, tail_part / 200);
  }
  // Exact AMSS top 10 by brute force.
  std::vector<const engine::FeatureSequence*> poses;
  for (const auto& p : archive) poses.push_back(&p.poses);
  std::vector<std::vector<int>> truth(n_queries);
  t0 = Clock::now();
  for (int q = 0; q < n_queries; ++q) {
    const auto s = engine::ScoreBatch(engine::Measure::kAmss, queries[q].poses, poses, {}, 0);
    std::vector<float> neg(s.size());
    for (size_t i = 0; i < s.size(); ++i) neg[i] = -static_cast<float>(s[i].score);
    truth[q] = Nearest(neg, kTopK);
    if (flags.diag && q < 6) {
      std::printf("query %d (clip %d, %d rows):", q, query_clips[q], queries[q].poses.length());
      for (int i : Nearest(neg, 15)) {
        std::printf(" [%d c%d s%.2f n%d %.4f]", i, i % n_clips, speeds[i],
                    archive[i].poses.length(), -neg[i]);
      }
      std::printf("\n");
    }
  }
  std::printf("exact AMSS: %.1f ms per query (wall, 2 threads)\n", Ms(t0) / n_queries);

  const std::vector<int> counts = {100, 250, 500, 1000, 2500};
  auto report = [&](const std::string& name, const std::function<std::vector<int>(int, int)>& pick,
                    double ms_per_query) {
    std::printf("  %-34s", name.c_str());
    for (int n : counts) {
      double r = 0;
      for (int q = 0; q < n_queries; ++q) r += Recall(truth[q], pick(q, n));
      std::printf(" %5d: %.3f", n, r / n_queries);
    }
    std::printf("   (%.2f ms/query)\n", ms_per_query);
  };

  // Vector designs: one summary per motion, brute-force nearest.
  struct Design {
    std::string name;
    std::function<Eigen::VectorXf(const engine::Prepared&)> summary;
  };
  std::vector<Design> designs;
  designs.push_back({"pose-paa (stored summary)", [&](const engine::Prepared& p) {
                       return engine::SummaryVector(p.poses, config.summary);
                     }});
  for (int h : {1, 4}) {
    for (int segments : {1, 4, 16}) {
      designs.push_back({"dir-paa h" + std::to_string(h) + " S" + std::to_string(segments),
                         [h, segments](const engine::Prepared& p) {
                           engine::SummaryOptions o;
                           o.segments = segments;
                           return engine::SummaryVector(UnitDifferences(p.poses, h), o);
                         }});
    }
  }
  std::vector<std::vector<float>> dist_pose(n_queries), dist_dir(n_queries);
  for (const Design& d : designs) {
    t0 = Clock::now();
    Eigen::MatrixXf points;
    for (int i = 0; i < copies; ++i) {
      const Eigen::VectorXf s = d.summary(archive[i]);
      if (i == 0) points.resize(copies, s.size());
      points.row(i) = s.transpose();
    }
    const double build_ms = Ms(t0);
    std::vector<std::vector<float>> dist(n_queries);
    t0 = Clock::now();
    for (int q = 0; q < n_queries; ++q) dist[q] = Distances(points, d.summary(queries[q]));
    report(
        d.name + " [" + std::to_string(points.cols()) + "]",
        [&](int q, int n) { return Nearest(dist[q], n); }, Ms(t0) / n_queries);
    if (d.name.rfind("dir", 0) == 0) {
      std::vector<std::vector<float>> ip(n_queries);
      for (int q = 0; q < n_queries; ++q) {
        const Eigen::VectorXf v = points * d.summary(queries[q]);
        for (Eigen::Index i = 0; i < v.size(); ++i) ip[q].push_back(-v[i]);
      }
      report(
          d.name + " inner product", [&](int q, int n) { return Nearest(ip[q], n); }, 0);
    }
    if (d.name.rfind("pose", 0) == 0) dist_pose = dist;
    if (d.name == "dir-paa h1 S4") dist_dir = dist;
    (void)build_ms;
  }

  // Alignment-free direction statistics of the unit differences U (rows u_k): the first
  // moment mu = mean u_k (mu_a . mu_b = mean cos over all pairs) and the second moment
  // C = mean u_k u_k^T (<C_a, C_b> = mean cos^2 over all pairs); ranked by inner product.
  {
    auto moments = [](const engine::Prepared& p, Eigen::VectorXf* mu, Eigen::MatrixXf* c) {
      const engine::FeatureSequence u = UnitDifferences(p.poses, 1);
      *mu = u.features.colwise().mean().transpose();
      *c = u.features.transpose() * u.features / static_cast<float>(u.length());
    };
    std::vector<Eigen::VectorXf> mus(copies), qmus(n_queries);
    std::vector<Eigen::MatrixXf> cs(copies), qcs(n_queries);
    for (int i = 0; i < copies; ++i) moments(archive[i], &mus[i], &cs[i]);
    for (int q = 0; q < n_queries; ++q) moments(queries[q], &qmus[q], &qcs[q]);
    std::vector<std::vector<float>> d1(n_queries), d2(n_queries), d12(n_queries), dn2(n_queries);
    for (int q = 0; q < n_queries; ++q) {
      for (int i = 0; i < copies; ++i) {
        const float ip1 = qmus[q].dot(mus[i]);
        const float ip2 = (qcs[q].array() * cs[i].array()).sum();
        d1[q].push_back(-ip1);
        d2[q].push_back(-ip2);
        d12[q].push_back(-(ip1 + ip2));
        dn2[q].push_back(-ip2 / cs[i].norm());
      }
    }
    report(
        "mu . mu (mean cos)", [&](int q, int n) { return Nearest(d1[q], n); }, 0);
    report(
        "<C, C> (mean cos^2)", [&](int q, int n) { return Nearest(d2[q], n); }, 0);
    report(
        "mu.mu + <C,C>", [&](int q, int n) { return Nearest(d12[q], n); }, 0);
    report(
        "<C, C> / |C|", [&](int q, int n) { return Nearest(dn2[q], n); }, 0);
    // Diagnostics at full cost: mean clipped cosine over all pairs, and the mean over the
    // query's differences of their best clipped cosine.
    std::vector<std::vector<float>> dall(n_queries), dmax(n_queries);
    for (int q = 0; q < n_queries && flags.diag; ++q) {
      const engine::FeatureSequence uq = UnitDifferences(queries[q].poses, 1);
      for (int i = 0; i < copies; ++i) {
        const engine::FeatureSequence ub = UnitDifferences(archive[i].poses, 1);
        const Eigen::MatrixXf cosm = (uq.features * ub.features.transpose()).cwiseMax(0.0f);
        dall[q].push_back(-cosm.mean());
        dmax[q].push_back(-(cosm.rowwise().maxCoeff().mean() + cosm.colwise().maxCoeff().mean()));
      }
    }
    if (!dall[0].empty())
      report(
          "diag: mean clipped cos, all pairs", [&](int q, int n) { return Nearest(dall[q], n); },
          0);
    if (!dall[0].empty())
      report(
          "diag: mean best clipped cos", [&](int q, int n) { return Nearest(dmax[q], n); }, 0);
  }

  // Projected AMSS: the poses projected on the top r principal axes of the (uncentred) frame
  // differences of a sample, then the exact AMSS DP on them (cosines in the projected space);
  // optionally thinned in time.
  {
    Eigen::MatrixXf second =
        Eigen::MatrixXf::Zero(archive[0].poses.dims(), archive[0].poses.dims());
    for (int i = 0; i < copies; i += std::max(1, copies / 64)) {
      const auto& f = archive[i].poses.features;
      const Eigen::MatrixXf d = f.bottomRows(f.rows() - 1) - f.topRows(f.rows() - 1);
      second += d.transpose() * d;
    }
    Eigen::SelfAdjointEigenSolver<Eigen::MatrixXf> eig(second);
    const Eigen::VectorXf values = eig.eigenvalues().reverse();
    double total = values.sum(), run = 0;
    std::printf("difference energy in the top axes:");
    for (int k = 0; k < 12; ++k) std::printf(" %d:%.3f", k + 1, (run += values[k]) / total);
    std::printf("\n");
    Eigen::Index sample_rows = 0;
    std::vector<engine::FeatureMatrix> sample;
    for (int i = 0; i < copies; i += std::max(1, copies / 64)) {
      sample.push_back(engine::FrameDifferences(archive[i].poses));
      sample_rows += sample.back().rows();
    }
    engine::FeatureMatrix stacked(sample_rows, archive[0].poses.dims());
    for (Eigen::Index at = 0; const auto& d : sample) {
      stacked.middleRows(at, d.rows()) = d;
      at += d.rows();
    }
    for (int r : {8}) {
      const engine::FeatureMatrix axes = engine::AmssSketchAxes(stacked, r);
      std::vector<engine::AmssSketchMatrix> sketches(copies);
      for (int i = 0; i < copies; ++i) sketches[i] = engine::AmssSketch(archive[i].poses, axes);
      for (double fraction : {0.05, 0.1}) {
        engine::AmssBandOptions band;
        band.fraction = fraction;
        t0 = Clock::now();
        std::vector<std::vector<float>> db(n_queries);
        for (int q = 0; q < n_queries; ++q) {
          const engine::AmssSketchMatrix uq = engine::AmssSketch(queries[q].poses, axes);
          db[q].resize(copies);
          std::vector<std::thread> pool;
          for (int t = 0; t < 2; ++t) {
            pool.emplace_back([&, t] {
              for (int i = t; i < copies; i += 2) {
                db[q][i] = -static_cast<float>(engine::AmssBandEstimate(uq, sketches[i], band));
              }
            });
          }
          for (auto& th : pool) th.join();
        }
        double ms = Ms(t0) / n_queries;
        {
          // One thread, one query: the estimate against the exact scorer on the same pairs.
          const engine::AmssSketchMatrix uq = engine::AmssSketch(queries[0].poses, axes);
          auto t1 = Clock::now();
          double sink = 0;
          for (int i = 0; i < copies; ++i) sink += engine::AmssBandEstimate(uq, sketches[i], band);
          const double est_ms = Ms(t1);
          double band_cells = 0, all_cells = 0;
          for (int i = 0; i < copies; ++i) {
            const double n = uq.rows(), m = sketches[i].rows();
            const double slope = n > 1 ? (m - 1) / (n - 1) : 0;
            const double half =
                std::max({4.0, std::floor(fraction * std::max(n, m)), std::ceil(slope) + 1});
            band_cells += n * std::min(m, 2 * half + 2);
            all_cells += n * m;
          }
          std::printf("    cells: band %.3g, all %.3g\n", band_cells, all_cells);
          t1 = Clock::now();
          const auto s = engine::ScoreBatch(engine::Measure::kAmss, queries[0].poses, poses, {}, 1);
          std::printf("    one thread, query 0: estimate %.1f ms, exact %.1f ms (%g %g)\n", est_ms,
                      Ms(t1), sink, s[0].score);
          ms = est_ms;
        }
        char name[64];
        std::snprintf(name, sizeof(name), "band estimate r=%d band %.2f", r, fraction);
        report(
            name, [&](int q, int n) { return Nearest(db[q], n); }, ms);
      }
    }
    for (int r : {3, 6, 12}) {
      if (!flags.projected) break;
      const Eigen::MatrixXf basis = eig.eigenvectors().rightCols(r);
      auto project = [&](const engine::FeatureSequence& p) {
        return engine::MakeSequence(p.features * basis, p.frame_rate_hz);
      };
      std::vector<engine::FeatureSequence> proj;
      for (const auto& p : archive) proj.push_back(project(p.poses));
      std::vector<const engine::FeatureSequence*> ptrs;
      for (const auto& p : proj) ptrs.push_back(&p);
      t0 = Clock::now();
      std::vector<std::vector<float>> dp(n_queries);
      for (int q = 0; q < n_queries; ++q) {
        const auto s =
            engine::ScoreBatch(engine::Measure::kAmss, project(queries[q].poses), ptrs, {}, 0);
        for (const auto& x : s) dp[q].push_back(-static_cast<float>(x.score));
      }
      const double ms = Ms(t0) / n_queries;
      report(
          "projected amss r=" + std::to_string(r) + " over all",
          [&](int q, int n) { return Nearest(dp[q], n); }, ms);
    }
  }

  // Block AMSS: the unit differences averaged over blocks of r (NOT renormalised), so that the
  // dot product of two block means is exactly the mean cosine over the r x r cells of the
  // block pair; then the AMSS DP over blocks (clipped at 0, per path cell).
  for (int r : {2, 4, 8, 16}) {
    if (!flags.blocks) break;
    auto blocks = [r](const engine::Prepared& p) {
      const engine::FeatureSequence u = UnitDifferences(p.poses, 1);
      const Eigen::Index nb = (u.length() + r - 1) / r;
      Eigen::MatrixXf out(nb, u.dims());
      for (Eigen::Index b = 0; b < nb; ++b) {
        const Eigen::Index first = b * r, count = std::min<Eigen::Index>(r, u.length() - first);
        out.row(b) = u.features.middleRows(first, count).colwise().mean();
      }
      return out;
    };
    std::vector<Eigen::MatrixXf> bs(copies);
    for (int i = 0; i < copies; ++i) bs[i] = blocks(archive[i]);
    t0 = Clock::now();
    std::vector<std::vector<float>> dblock(n_queries);
    for (int q = 0; q < n_queries; ++q) {
      const Eigen::MatrixXf bq = blocks(queries[q]);
      dblock[q].resize(copies);
      std::vector<std::thread> pool;
      for (int t = 0; t < 2; ++t) {
        pool.emplace_back([&, t] {
          std::vector<float> prev, cur;
          std::vector<int> pc, cc;
          for (int i = t; i < copies; i += 2) {
            const Eigen::MatrixXf c = (bq * bs[i].transpose()).cwiseMax(0.0f);
            const Eigen::Index n = c.rows(), m = c.cols();
            prev.assign(m, 0), cur.assign(m, 0), pc.assign(m, 0), cc.assign(m, 0);
            for (Eigen::Index a = 0; a < n; ++a) {
              for (Eigen::Index b = 0; b < m; ++b) {
                float best;
                int cells;
                if (a == 0 && b == 0)
                  best = 0, cells = 0;
                else if (a == 0)
                  best = cur[b - 1], cells = cc[b - 1];
                else if (b == 0)
                  best = prev[b], cells = pc[b];
                else {
                  best = prev[b - 1], cells = pc[b - 1];
                  if (prev[b] > best) best = prev[b], cells = pc[b];
                  if (cur[b - 1] > best) best = cur[b - 1], cells = cc[b - 1];
                }
                cur[b] = best + c(a, b);
                cc[b] = cells + 1;
              }
              std::swap(prev, cur);
              std::swap(pc, cc);
            }
            dblock[q][i] = -(prev[m - 1] / pc[m - 1]);
          }
        });
      }
      for (auto& th : pool) th.join();
    }
    const double ms = Ms(t0) / n_queries;
    report(
        "block amss r=" + std::to_string(r) + " over all",
        [&](int q, int n) { return Nearest(dblock[q], n); }, ms);
  }

  // Landmarks: each motion as its exact AMSS scores against L reference motions (archive
  // motions spread over the ids); the hub score is a motion's mean over them.
  for (int landmarks : {16, 64}) {
    if (!flags.landmarks) break;
    t0 = Clock::now();
    std::vector<const engine::FeatureSequence*> refs;
    for (int l = 0; l < landmarks; ++l) refs.push_back(&archive[(l * 7919) % copies].poses);
    auto embed = [&](const engine::Prepared& p) {
      const auto s = engine::ScoreBatch(engine::Measure::kAmss, p.poses, refs, {}, 0);
      Eigen::VectorXf v(landmarks);
      for (int l = 0; l < landmarks; ++l) v[l] = static_cast<float>(s[l].score);
      return v;
    };
    Eigen::MatrixXf emb(copies, landmarks);
    for (int i = 0; i < copies; ++i) emb.row(i) = embed(archive[i]).transpose();
    const double build_ms = Ms(t0);
    std::vector<std::vector<float>> dl2(n_queries), dhub(n_queries), dip(n_queries),
        dmix(n_queries);
    const Eigen::VectorXf hub = emb.rowwise().mean();
    for (int q = 0; q < n_queries; ++q) {
      const Eigen::VectorXf e = embed(queries[q]);
      const Eigen::VectorXf ip = emb * e;
      for (int i = 0; i < copies; ++i) {
        dl2[q].push_back((emb.row(i).transpose() - e).squaredNorm());
        dhub[q].push_back(-hub[i]);
        dip[q].push_back(-ip[i]);
      }
    }
    const std::string tag = "landmarks " + std::to_string(landmarks);
    report(
        tag + " L2", [&](int q, int n) { return Nearest(dl2[q], n); }, build_ms / copies);
    report(
        tag + " inner product", [&](int q, int n) { return Nearest(dip[q], n); }, 0);
    report(
        tag + " hub score only", [&](int q, int n) { return Nearest(dhub[q], n); }, 0);
    // Half the pool from the pose PAA, half the hubs.
    report(
        tag + " pose half + hubs half",
        [&](int q, int n) {
          std::vector<int> out = Nearest(dist_pose[q], n / 2);
          for (int i : Nearest(dhub[q], n)) {
            if (static_cast<int>(out.size()) >= n) break;
            if (std::find(out.begin(), out.end(), i) == out.end()) out.push_back(i);
          }
          return out;
        },
        0);
  }

  // Two-stage: first-stage N1, cheap AMSS on every R-th pose keeps the best n.
  for (int r : {2, 4, 8}) {
    if (!flags.two_stage) break;
    std::vector<engine::FeatureSequence> thin;
    const bool sampled = !flags.thin;
    for (const auto& p : archive)
      thin.push_back(sampled ? SampledDifferences(p.poses, r) : Thinned(p.poses, r));
    std::vector<engine::FeatureSequence> thin_q;
    for (const auto& p : queries)
      thin_q.push_back(sampled ? SampledDifferences(p.poses, r) : Thinned(p.poses, r));
    for (int n1 : {1000, copies}) {
      if (n1 > copies) continue;
      for (int first = 0; first < 2; ++first) {
        const auto& dist = first == 0 ? dist_pose : dist_dir;
        if (dist[0].empty()) continue;
        std::vector<std::vector<float>> cheap(n_queries);
        std::vector<std::vector<int>> pool(n_queries);
        t0 = Clock::now();
        for (int q = 0; q < n_queries; ++q) {
          pool[q] = Nearest(dist[q], n1);
          std::vector<const engine::FeatureSequence*> c;
          for (int i : pool[q]) c.push_back(&thin[i]);
          const auto s = engine::ScoreBatch(engine::Measure::kAmss, thin_q[q], c, {}, 0);
          cheap[q].resize(s.size());
          for (size_t i = 0; i < s.size(); ++i) cheap[q][i] = -static_cast<float>(s[i].score);
        }
        const double ms = Ms(t0) / n_queries;
        report(
            std::string(first == 0 ? "pose" : "dir h1S4") + " N1=" + std::to_string(n1) +
                " + amss/" + std::to_string(r),
            [&](int q, int n) {
              std::vector<int> out;
              for (int i : Nearest(cheap[q], n)) out.push_back(pool[q][i]);
              return out;
            },
            ms);
      }
    }
  }
  return 0;
}
