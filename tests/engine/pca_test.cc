// Tests of engine/pca.h: orthonormal components, variances of a hand-made data set, exact
// reconstruction of a low-rank data set, and the byte encoding (round trip, every corruption).
#include "engine/pca.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <random>

#include "tests/testing/status_matchers.h"

namespace mocapdb::engine {
namespace {

using ::mocapdb::testing::StatusIs;

Eigen::MatrixXf RandomLowRank(int n, int d, int rank, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<float> normal;
  Eigen::MatrixXf basis(rank, d), coeff(n, rank);
  for (Eigen::Index i = 0; i < basis.size(); ++i) basis.data()[i] = normal(rng);
  for (Eigen::Index i = 0; i < coeff.size(); ++i) coeff.data()[i] = 3 * normal(rng);
  Eigen::RowVectorXf offset(d);
  for (int j = 0; j < d; ++j) offset(j) = normal(rng);
  return (coeff * basis).rowwise() + offset;
}

TEST(PcaTest, AxisAlignedDataGivesAxesAndVariances) {
  // Points on the x axis spread 4x as much as on the y axis; z constant.
  Eigen::MatrixXf rows(4, 3);
  rows << -2, 0, 5,  //
      2, 0, 5,       //
      0, -1, 5,      //
      0, 1, 5;
  const PcaModel m = FitPca(rows, 2);
  EXPECT_TRUE(m.mean.isApprox(Eigen::Vector3f(0, 0, 5)));
  EXPECT_TRUE(m.components.row(0).isApprox(Eigen::RowVector3f(1, 0, 0), 1e-6f));
  EXPECT_TRUE(m.components.row(1).isApprox(Eigen::RowVector3f(0, 1, 0), 1e-6f));
  EXPECT_FLOAT_EQ(m.variances(0), 2.0f);  // (4 + 4) / 4
  EXPECT_FLOAT_EQ(m.variances(1), 0.5f);  // (1 + 1) / 4
  EXPECT_TRUE(Project(m, Eigen::Vector3f(1, 2, 5)).isApprox(Eigen::Vector2f(1, 2), 1e-6f));
}

TEST(PcaTest, ComponentsAreOrthonormalAndSorted) {
  const Eigen::MatrixXf rows = RandomLowRank(200, 12, 12, 3);
  const PcaModel m = FitPca(rows, 8);
  ASSERT_EQ(m.components.rows(), 8);
  ASSERT_EQ(m.components.cols(), 12);
  const Eigen::MatrixXf gram = m.components * m.components.transpose();
  EXPECT_TRUE(gram.isApprox(Eigen::MatrixXf::Identity(8, 8), 1e-5f)) << gram;
  for (int c = 1; c < 8; ++c) EXPECT_GE(m.variances(c - 1), m.variances(c));
}

TEST(PcaTest, ProjectionOfLowRankDataReconstructsIt) {
  const Eigen::MatrixXf rows = RandomLowRank(100, 20, 3, 5);
  const PcaModel m = FitPca(rows, 3);
  for (int i = 0; i < rows.rows(); ++i) {
    const Eigen::VectorXf x = rows.row(i).transpose();
    const Eigen::VectorXf back = Reconstruct(m, Project(m, x));
    EXPECT_LT((back - x).norm(), 1e-3f * (1 + x.norm())) << "row " << i;
  }
  // Components past the rank carry no variance.
  const PcaModel m5 = FitPca(rows, 5);
  EXPECT_LT(m5.variances(3), 1e-3f);
  EXPECT_LT(m5.variances(4), 1e-3f);
}

TEST(PcaTest, FitIsDeterministic) {
  const Eigen::MatrixXf rows = RandomLowRank(50, 6, 6, 9);
  const PcaModel a = FitPca(rows, 4);
  const PcaModel b = FitPca(rows, 4);
  EXPECT_EQ(a.components, b.components);
  EXPECT_EQ(EncodePca(a), EncodePca(b));
}

TEST(PcaTest, EncodeDecodeRoundTrip) {
  const PcaModel m = FitPca(RandomLowRank(30, 7, 7, 1), 4);
  const std::string bytes = EncodePca(m);
  EXPECT_EQ(bytes.size(), 32u + 4u * (7 + 4 + 4 * 7));
  MOCAPDB_ASSERT_OK_AND_ASSIGN(PcaModel back, DecodePca(bytes));
  EXPECT_EQ(back.mean, m.mean);
  EXPECT_EQ(back.components, m.components);
  EXPECT_EQ(back.variances, m.variances);
}

TEST(PcaTest, DecodeRejectsCorruption) {
  const std::string good = EncodePca(FitPca(RandomLowRank(30, 7, 7, 1), 4));
  EXPECT_THAT(DecodePca(""), StatusIs(StatusCode::kCorruption, "pca: truncated: 0 bytes"));
  EXPECT_THAT(DecodePca(good.substr(0, good.size() - 1)),
              StatusIs(StatusCode::kCorruption, "pca: length"));
  EXPECT_THAT(DecodePca(std::string(good.size(), 'x')),
              StatusIs(StatusCode::kCorruption, "pca: bad magic"));
  std::string version = good;
  version[8] = 2;
  EXPECT_THAT(DecodePca(version), StatusIs(StatusCode::kCorruption, "pca: unsupported version 2"));
  std::string shape = good;
  shape[16] = 9;  // k = 9 > d = 7
  EXPECT_THAT(DecodePca(shape), StatusIs(StatusCode::kCorruption, "pca: bad shape d=7 k=9"));
  std::string flipped = good;
  flipped[40] ^= 0x10;
  EXPECT_THAT(DecodePca(flipped), StatusIs(StatusCode::kCorruption, "pca: checksum mismatch"));
  // Every truncation and every single flipped byte is caught; none crashes.
  for (size_t len = 0; len < good.size(); ++len) {
    EXPECT_EQ(DecodePca(good.substr(0, len)).status().code(), StatusCode::kCorruption) << len;
  }
  for (size_t i = 0; i < good.size(); ++i) {
    std::string bad = good;
    bad[i] ^= 0x5a;
    EXPECT_EQ(DecodePca(bad).status().code(), StatusCode::kCorruption) << i;
  }
}

}  // namespace
}  // namespace mocapdb::engine
