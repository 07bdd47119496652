// Gap filling of joint positions: see gaps.h.
#include "engine/gaps.h"

#include <cmath>
#include <string>

namespace mocapdb::engine {
namespace {

constexpr char kPlace[] = "gaps";

// Fills one column in place by linear interpolation, ends held. REQUIRES a valid value in it.
int FillColumn(PoseMatrix* positions, Eigen::Index col) {
  const Eigen::Index n = positions->rows();
  int filled = 0;
  Eigen::Index last_valid = -1;
  for (Eigen::Index f = 0; f < n; ++f) {
    if (std::isnan((*positions)(f, col))) continue;
    const double b = (*positions)(f, col);
    if (last_valid < 0) {
      for (Eigen::Index g = 0; g < f; ++g) (*positions)(g, col) = static_cast<float>(b);
      filled += static_cast<int>(f);
    } else if (f - last_valid > 1) {
      const double a = (*positions)(last_valid, col);
      const double span = static_cast<double>(f - last_valid);
      for (Eigen::Index g = last_valid + 1; g < f; ++g) {
        (*positions)(g, col) =
            static_cast<float>(a + (b - a) * static_cast<double>(g - last_valid) / span);
        ++filled;
      }
    }
    last_valid = f;
  }
  const float hold = (*positions)(last_valid, col);
  for (Eigen::Index g = last_valid + 1; g < n; ++g) {
    (*positions)(g, col) = hold;
    ++filled;
  }
  return filled;
}

}  // namespace

std::string_view GapFillName(GapFill gaps) {
  return gaps == GapFill::kReject ? "reject" : "interpolate";
}

Result<GapFill> ParseGapFill(std::string_view name) {
  if (name == "interpolate") return GapFill::kInterpolate;
  if (name == "reject") return GapFill::kReject;
  return Status::InvalidArgument(
      kPlace, "unknown gap policy '" + std::string(name) + "' (expected interpolate or reject)");
}

bool HasGaps(const PoseMatrix& positions, const std::vector<int>& joints) {
  for (Eigen::Index f = 0; f < positions.rows(); ++f) {
    for (int j : joints) {
      for (int a = 0; a < 3; ++a) {
        if (std::isnan(positions(f, 3 * j + a))) return true;
      }
    }
  }
  return false;
}

std::vector<int> JointsWithoutValidFrame(const PoseMatrix& positions) {
  std::vector<int> dead;
  if (positions.rows() == 0) return dead;
  for (Eigen::Index j = 0; 3 * j + 2 < positions.cols(); ++j) {
    for (int a = 0; a < 3; ++a) {
      if (positions.col(3 * j + a).array().isNaN().all()) {
        dead.push_back(static_cast<int>(j));
        break;
      }
    }
  }
  return dead;
}

Result<int> FillGaps(const Skeleton& skeleton, const std::vector<int>& joints,
                     PoseMatrix* positions) {
  MOCAPDB_DCHECK(positions->cols() == 3 * skeleton.joint_count(),
                 "FillGaps: positions do not match the skeleton");
  const Eigen::Index n = positions->rows();
  // Check every column first, so that an error leaves the positions unchanged.
  for (int j : joints) {
    if (j < 0 || j >= skeleton.joint_count()) {
      return Status::InvalidArgument(kPlace,
                                     "joint index " + std::to_string(j) + " out of range for " +
                                         std::to_string(skeleton.joint_count()) + " joints");
    }
    for (int a = 0; a < 3; ++a) {
      if (n > 0 && positions->col(3 * j + a).array().isNaN().all()) {
        return Status::InvalidArgument(kPlace, "joint " + skeleton.joints[j].name +
                                                   " has no valid frame (all " + std::to_string(n) +
                                                   " frames are gaps)");
      }
    }
  }
  int filled = 0;
  for (int j : joints) {
    for (int a = 0; a < 3; ++a) {
      if (positions->col(3 * j + a).array().isNaN().any()) {
        filled += FillColumn(positions, 3 * j + a);
      }
    }
  }
  return filled;
}

}  // namespace mocapdb::engine
