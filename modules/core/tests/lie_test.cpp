// One generic property suite run on every Lie group (as Sophus does), plus group-specific checks.
#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "aeroptam/core/lie.hpp"

namespace aeroptam {
namespace {

// Traits that tell the generic suite how to use each group.
template <class G>
struct GroupTraits;

template <>
struct GroupTraits<SO3> {
  static constexpr int kDof = 3;
  using Tangent = Vec3;
  using Matrix = Mat3;
  static Matrix matrix(const SO3& g) { return g.matrix(); }
  // hat operator of the Lie algebra, as a matrix of the same size as matrix().
  static Matrix algebra(const Tangent& xi) { return hat(xi); }
};
template <>
struct GroupTraits<SE3> {
  static constexpr int kDof = 6;
  using Tangent = Vec6;
  using Matrix = Mat4;
  static Matrix matrix(const SE3& g) { return g.matrix(); }
  static Matrix algebra(const Tangent& xi) {
    Matrix m = Matrix::Zero();
    m.topLeftCorner<3, 3>() = hat(xi.tail<3>());
    m.topRightCorner<3, 1>() = xi.head<3>();
    return m;
  }
};
template <>
struct GroupTraits<Sim3> {
  static constexpr int kDof = 7;
  using Tangent = Vec7;
  using Matrix = Mat4;
  static Matrix matrix(const Sim3& g) { return g.matrix(); }
  static Matrix algebra(const Tangent& xi) {
    Matrix m = Matrix::Zero();
    m.topLeftCorner<3, 3>() = hat(xi.segment<3>(3)) + xi(6) * Mat3::Identity();
    m.topRightCorner<3, 1>() = xi.head<3>();
    return m;
  }
};

template <class G>
class LieGroupProperties : public ::testing::Test {
 protected:
  using Traits = GroupTraits<G>;
  using Tangent = typename Traits::Tangent;

  // Tangent vectors spanning the interesting regimes: zero, tiny, moderate, rotation near pi.
  std::vector<Tangent> samples() {
    std::vector<Tangent> out;
    out.push_back(Tangent::Zero());
    std::mt19937 rng(42);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (double mag : {1e-10, 1e-6, 1e-3, 0.3, 1.0, 2.0}) {
      for (int k = 0; k < 5; ++k) {
        Tangent xi;
        for (int i = 0; i < Traits::kDof; ++i) xi(i) = mag * u(rng);
        out.push_back(xi);
      }
    }
    Tangent near_pi = Tangent::Zero();
    // A rotation of 3.1 rad about x: omega_x is index 0 for SO3, 3 for SE3 and Sim3.
    near_pi(Traits::kDof == 3 ? 0 : 3) = 3.1;
    near_pi(Traits::kDof == 3 ? 1 : 0) = 0.2;
    out.push_back(near_pi);
    return out;
  }
};

using Groups = ::testing::Types<SO3, SE3, Sim3>;
TYPED_TEST_SUITE(LieGroupProperties, Groups);

TYPED_TEST(LieGroupProperties, ExpOfLogIsIdentityMap) {
  for (const auto& xi : this->samples()) {
    const TypeParam g = TypeParam::exp(xi);
    const TypeParam g2 = TypeParam::exp(g.log());
    EXPECT_LT((GroupTraits<TypeParam>::matrix(g) - GroupTraits<TypeParam>::matrix(g2)).norm(), 1e-9)
        << "xi = " << xi.transpose();
  }
}

TYPED_TEST(LieGroupProperties, LogOfExpRecoversSmallTangents) {
  for (const auto& xi : this->samples()) {
    if (xi.norm() > 2.5) continue;  // beyond pi the logarithm wraps
    const auto back = TypeParam::exp(xi).log();
    EXPECT_LT((back - xi).norm(), 1e-9 * std::max(1.0, xi.norm())) << "xi = " << xi.transpose();
  }
}

TYPED_TEST(LieGroupProperties, ExpMatchesMatrixExponential) {
  // exp of the algebra matrix by a long Taylor series (small arguments keep it exact).
  for (const auto& xi : this->samples()) {
    if (xi.norm() > 1.5) continue;
    using M = typename GroupTraits<TypeParam>::Matrix;
    const M A = GroupTraits<TypeParam>::algebra(xi);
    M term = M::Identity();
    M sum = M::Identity();
    for (int k = 1; k < 40; ++k) {
      term = term * A / static_cast<double>(k);
      sum += term;
    }
    EXPECT_LT((GroupTraits<TypeParam>::matrix(TypeParam::exp(xi)) - sum).norm(), 1e-10) << xi.transpose();
  }
}

TYPED_TEST(LieGroupProperties, InverseAndComposition) {
  const auto s = this->samples();
  for (size_t i = 1; i < s.size(); ++i) {
    const TypeParam a = TypeParam::exp(s[i]);
    const TypeParam b = TypeParam::exp(s[i - 1]);
    using M = typename GroupTraits<TypeParam>::Matrix;
    EXPECT_LT((GroupTraits<TypeParam>::matrix(a * a.inverse()) - M::Identity()).norm(), 1e-12);
    EXPECT_LT((GroupTraits<TypeParam>::matrix(a * b) - GroupTraits<TypeParam>::matrix(a) * GroupTraits<TypeParam>::matrix(b)).norm(), 1e-12);
  }
}

TYPED_TEST(LieGroupProperties, AdjointIdentity) {
  // g exp(xi) g^-1 == exp(Adj_g xi)
  const auto s = this->samples();
  for (size_t i = 1; i < s.size(); ++i) {
    const TypeParam g = TypeParam::exp(s[i]);
    auto xi = s[s.size() - i];
    xi *= 0.5;
    const TypeParam lhs = g * TypeParam::exp(xi) * g.inverse();
    const TypeParam rhs = TypeParam::exp(g.adjoint() * xi);
    EXPECT_LT((GroupTraits<TypeParam>::matrix(lhs) - GroupTraits<TypeParam>::matrix(rhs)).norm(), 1e-9);
  }
}

TYPED_TEST(LieGroupProperties, PointActionMatchesMatrix) {
  const Vec3 p(0.3, -1.2, 2.5);
  for (const auto& xi : this->samples()) {
    const TypeParam g = TypeParam::exp(xi);
    const auto M = GroupTraits<TypeParam>::matrix(g);
    Vec3 expected;
    if constexpr (std::is_same_v<TypeParam, SO3>) {
      expected = M * p;
    } else {
      expected = (M * p.homogeneous()).template head<3>();
    }
    EXPECT_LT(((g * p) - expected).norm(), 1e-12);
  }
}

// ---------------------------------------------------------------------------- Jacobians
TEST(SO3, LeftAndRightJacobiansMatchNumeric) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int trial = 0; trial < 20; ++trial) {
    const Vec3 w(u(rng), u(rng), u(rng));
    const double eps = 1e-6;
    Mat3 Jl_num, Jr_num;
    for (int i = 0; i < 3; ++i) {
      Vec3 dw = Vec3::Zero();
      dw(i) = eps;
      const Vec3 lp = (SO3::exp(w + dw) * SO3::exp(w).inverse()).log();
      const Vec3 lm = (SO3::exp(w - dw) * SO3::exp(w).inverse()).log();
      Jl_num.col(i) = (lp - lm) / (2 * eps);
      const Vec3 rp = (SO3::exp(w).inverse() * SO3::exp(w + dw)).log();
      const Vec3 rm = (SO3::exp(w).inverse() * SO3::exp(w - dw)).log();
      Jr_num.col(i) = (rp - rm) / (2 * eps);
    }
    EXPECT_LT((SO3::left_jacobian(w) - Jl_num).norm(), 1e-7);
    EXPECT_LT((SO3::right_jacobian(w) - Jr_num).norm(), 1e-7);
    EXPECT_LT((SO3::left_jacobian(w) * SO3::left_jacobian_inverse(w) - Mat3::Identity()).norm(), 1e-10);
    EXPECT_LT((SO3::right_jacobian(w) * SO3::right_jacobian_inverse(w) - Mat3::Identity()).norm(), 1e-10);
  }
}

TEST(SE3, PointJacobianMatchesNumeric) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 20; ++trial) {
    Vec6 xi;
    for (int i = 0; i < 6; ++i) xi(i) = u(rng);
    const SE3 T = SE3::exp(xi);
    const Vec3 p(u(rng), u(rng), 3 + u(rng));
    const Vec3 q = T * p;
    Mat36 J_num;
    const double eps = 1e-6;
    for (int i = 0; i < 6; ++i) {
      Vec6 d = Vec6::Zero();
      d(i) = eps;
      J_num.col(i) = ((SE3::exp(d) * T) * p - (SE3::exp(-d) * T) * p) / (2 * eps);
    }
    EXPECT_LT((SE3::point_jacobian_left(q) - J_num).norm(), 1e-8);
  }
}

TEST(SO3, FromMatrixProjectsNoisyRotation) {
  const SO3 R = SO3::exp(Vec3(0.2, -0.4, 1.1));
  Mat3 M = R.matrix();
  M(0, 1) += 1e-4;
  const SO3 Rp = SO3::from_matrix(M);
  EXPECT_LT((Rp.matrix() - R.matrix()).norm(), 2e-4);
  EXPECT_NEAR(Rp.matrix().determinant(), 1.0, 1e-12);
}

TEST(Sim3, TransformPoseMovesCameraCentre) {
  const Sim3 S(2.0, SO3::exp(Vec3(0, 0, 0.5)), Vec3(1, 2, 3));
  const SE3 T_w_c(SO3::exp(Vec3(0.1, 0.2, 0.3)), Vec3(0.5, -0.5, 1.0));
  const SE3 out = S.transform_pose(T_w_c);
  EXPECT_LT((out.translation() - S * T_w_c.translation()).norm(), 1e-12);
  EXPECT_LT((out.rotation() - S.so3().matrix() * T_w_c.rotation()).norm(), 1e-12);
}

// ---------------------------------------------------------------------------- Umeyama
TEST(Umeyama, RecoversKnownSimilarityExactly) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const Sim3 truth(0.37, SO3::exp(Vec3(0.3, -0.8, 1.9)), Vec3(4.0, -1.0, 0.5));
  std::vector<Vec3> src, dst;
  for (int i = 0; i < 50; ++i) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.push_back(truth * src.back());
  }
  const auto est = align_umeyama(src, dst, true);
  ASSERT_TRUE(est.has_value());
  EXPECT_NEAR(est->scale(), 0.37, 1e-10);
  EXPECT_LT((est->matrix() - truth.matrix()).norm(), 1e-9);
}

TEST(Umeyama, RigidAlignmentKeepsUnitScale) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-2.0, 2.0);
  const SE3 truth(SO3::exp(Vec3(-0.3, 0.1, 0.7)), Vec3(0.1, 0.2, 0.3));
  std::vector<Vec3> src, dst;
  for (int i = 0; i < 30; ++i) {
    src.emplace_back(u(rng), u(rng), u(rng));
    dst.push_back(truth * src.back());
  }
  const auto est = align_umeyama(src, dst, false);
  ASSERT_TRUE(est.has_value());
  EXPECT_DOUBLE_EQ(est->scale(), 1.0);
  EXPECT_LT((est->matrix() - truth.matrix()).norm(), 1e-9);
}

TEST(Umeyama, RejectsDegenerateInput) {
  std::vector<Vec3> line = {Vec3(0, 0, 0), Vec3(1, 1, 1), Vec3(2, 2, 2), Vec3(3, 3, 3)};
  EXPECT_FALSE(align_umeyama(line, line, true).has_value());
  EXPECT_FALSE(align_umeyama({Vec3::Zero(), Vec3::UnitX()}, {Vec3::Zero(), Vec3::UnitX()}, true).has_value());
  EXPECT_FALSE(align_umeyama({Vec3::Zero(), Vec3::UnitX(), Vec3::UnitY()}, {Vec3::Zero()}, true).has_value());
}

}  // namespace
}  // namespace aeroptam
