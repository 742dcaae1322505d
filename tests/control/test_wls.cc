// WLS allocator: checked against an independent brute-force solve of the same
// small QP (every assignment free / at lower / at upper of each input), against
// the KKT conditions, and against plain least squares when no bound is active.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "tiltsitter/control/wls.h"

// Heap-allocation counter for the NoHeapAllocation test: malloc/calloc/realloc
// of this executable forward to glibc and count only while a thread enables it
// (Eigen allocates through malloc, not operator new). Left out under
// sanitizers, which provide their own malloc.
#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(memory_sanitizer) || \
    __has_feature(thread_sanitizer)
#define TILTSITTER_WLS_SANITIZED 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TILTSITTER_WLS_SANITIZED 1
#endif
#if defined(__GLIBC__) && !defined(TILTSITTER_WLS_SANITIZED)
#define TILTSITTER_WLS_COUNT_MALLOC 1
namespace {
thread_local bool g_count_allocations = false;
thread_local long g_allocations = 0;
}  // namespace
extern "C" {
void* __libc_malloc(size_t) noexcept;
void* __libc_calloc(size_t, size_t) noexcept;
void* __libc_realloc(void*, size_t) noexcept;
void* malloc(size_t n) noexcept {
  if (g_count_allocations) ++g_allocations;
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t size) noexcept {
  if (g_count_allocations) ++g_allocations;
  return __libc_calloc(n, size);
}
void* realloc(void* ptr, size_t n) noexcept {
  if (g_count_allocations) ++g_allocations;
  return __libc_realloc(ptr, n);
}
}
#endif

namespace tiltsitter {
namespace {

// Cost agreement with the brute force: both solve the same QR-based least
// squares, so they agree to a few ulps times the conditioning (<= 4e-13 seen);
// 1e-9 is the acceptance line of the issue.
constexpr double kCostRelTol = 1e-9;
// KKT tolerances on g_j = a_j^T (A u - b), in roundoff units. A bound's
// multiplier is checked against the roundoff of its own evaluation from u,
// eps |a_j|^T (|A| |u| + |b|) (an evaluation that is only good to about that:
// the solver takes its multipliers from the QR instead, and the tests that
// need their sign compare with the brute force); a free input's gradient also
// carries the solve error from the other columns, which only the norm-wise
// eps |a_j| (|A| |u| + |b|) bounds (seen: <= 1.5 units).
constexpr double kKktRoundoffUnits = 1000;
// Distance (relative to max(1, |bound|)) under which an input counts as at its bound.
constexpr double kBoundTol = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();

struct Stacked {
  Eigen::MatrixXd A;
  Eigen::VectorXd b;
};

// A = [sqrt(gamma) Wv G ; Wu], b = [sqrt(gamma) Wv v ; Wu up], built entry by entry.
template <int NU, int NV>
Stacked Stack(const WlsProblem<NU, NV>& p) {
  Stacked s{Eigen::MatrixXd::Zero(NV + NU, NU), Eigen::VectorXd::Zero(NV + NU)};
  for (int i = 0; i < NV; ++i) {
    for (int j = 0; j < NU; ++j) s.A(i, j) = std::sqrt(p.gamma) * p.wv[i] * p.G(i, j);
    s.b[i] = std::sqrt(p.gamma) * p.wv[i] * p.v[i];
  }
  for (int j = 0; j < NU; ++j) {
    s.A(NV + j, j) = p.wu[j];
    s.b[NV + j] = p.wu[j] * p.up[j];
  }
  return s;
}

// The cost as written in the paper, summed term by term.
template <int NU, int NV>
double Cost(const WlsProblem<NU, NV>& p, const Eigen::Matrix<double, NU, 1>& u) {
  double c = 0;
  for (int j = 0; j < NU; ++j) c += std::pow(p.wu[j] * (u[j] - p.up[j]), 2);
  for (int i = 0; i < NV; ++i) {
    double gu = 0;
    for (int j = 0; j < NU; ++j) gu += p.G(i, j) * u[j];
    c += p.gamma * std::pow(p.wv[i] * (gu - p.v[i]), 2);
  }
  return c;
}

template <int NU>
struct BruteForce {
  Eigen::Matrix<double, NU, 1> u;
  double cost = kInf;
};

// Global minimum over all 3^NU assignments (free / at lower / at upper): the
// reduced least squares on the free inputs, kept when feasible. The optimum is
// the feasible candidate of its own active pattern, so it is always found.
template <int NU, int NV>
BruteForce<NU> SolveBruteForce(const WlsProblem<NU, NV>& p) {
  const Stacked s = Stack(p);
  BruteForce<NU> best;
  int n_assign = 1;
  for (int j = 0; j < NU; ++j) n_assign *= 3;
  for (int code = 0; code < n_assign; ++code) {
    Eigen::Matrix<double, NU, 1> u;
    std::vector<int> free;
    bool skip = false;
    for (int j = 0, c = code; j < NU; ++j, c /= 3) {
      const int state = c % 3;  // 0 free, 1 lower, 2 upper
      if (state == 0) {
        free.push_back(j);
        u[j] = 0;
      } else {
        u[j] = state == 1 ? p.umin[j] : p.umax[j];
        skip |= !std::isfinite(u[j]);
      }
    }
    if (skip) continue;
    if (!free.empty()) {
      Eigen::MatrixXd Af(NV + NU, static_cast<int>(free.size()));
      Eigen::VectorXd rhs = s.b - s.A * u;  // u is zero on the free inputs
      for (size_t k = 0; k < free.size(); ++k) Af.col(k) = s.A.col(free[k]);
      const Eigen::VectorXd uf = Af.colPivHouseholderQr().solve(rhs);
      bool feasible = true;
      for (size_t k = 0; k < free.size(); ++k) {
        const int j = free[k];
        const double tol_lo = kBoundTol * std::max(1.0, std::abs(p.umin[j]));
        const double tol_hi = kBoundTol * std::max(1.0, std::abs(p.umax[j]));
        feasible &= uf[k] >= p.umin[j] - tol_lo && uf[k] <= p.umax[j] + tol_hi;
        u[j] = std::clamp(uf[k], p.umin[j], p.umax[j]);
      }
      if (!feasible) continue;
    }
    const double c = Cost(p, u);
    if (c < best.cost) {
      best.cost = c;
      best.u = u;
    }
  }
  return best;
}

// KKT conditions of u: feasible; gradient zero on free inputs, pushing against
// the bound (multiplier >= 0) on bounded ones; `active` consistent with u.
template <int NU, int NV>
void ExpectKkt(const WlsProblem<NU, NV>& p, const WlsResult<NU>& r) {
  const Stacked s = Stack(p);
  const Eigen::VectorXd res = s.A * r.u - s.b;
  const Eigen::VectorXd grad = s.A.transpose() * res;  // half the cost gradient
  const Eigen::VectorXd magnitude = s.A.cwiseAbs() * r.u.cwiseAbs() + s.b.cwiseAbs();
  const double eps = std::numeric_limits<double>::epsilon();
  const double normwise = s.A.norm() * r.u.norm() + s.b.norm();
  for (int j = 0; j < NU; ++j) {
    ASSERT_GE(r.u[j], p.umin[j]) << "input " << j;
    ASSERT_LE(r.u[j], p.umax[j]) << "input " << j;
    if (r.active[j] < 0) {
      EXPECT_EQ(r.u[j], p.umin[j]) << "input " << j;
    } else if (r.active[j] > 0) {
      EXPECT_EQ(r.u[j], p.umax[j]) << "input " << j;
    }
    if (p.umin[j] == p.umax[j]) continue;
    const double tol = kKktRoundoffUnits * eps * s.A.col(j).cwiseAbs().dot(magnitude);
    const bool at_lo = r.u[j] <= p.umin[j] + kBoundTol * std::max(1.0, std::abs(p.umin[j]));
    const bool at_hi = r.u[j] >= p.umax[j] - kBoundTol * std::max(1.0, std::abs(p.umax[j]));
    if (at_lo) {
      EXPECT_GE(grad[j], -tol) << "input " << j << " at lower bound";
    } else if (at_hi) {
      EXPECT_LE(grad[j], tol) << "input " << j << " at upper bound";
    } else {
      EXPECT_NEAR(grad[j], 0.0, kKktRoundoffUnits * eps * s.A.col(j).norm() * normwise)
          << "input " << j << " free";
    }
  }
}

double LogUniform(std::mt19937_64& rng, double lo, double hi) {
  return std::exp(std::uniform_real_distribution<double>(std::log(lo), std::log(hi))(rng));
}

// A random bounded problem shaped like the INDI allocation: effectiveness
// columns and rows of different magnitudes with some structural zeros, input
// weights over three decades, bounds of different widths (a few inputs fixed),
// a preferred input sometimes outside the box and an objective produced by an
// input partly outside it, so that some bounds are active and others not.
template <int NU, int NV>
WlsProblem<NU, NV> RandomProblem(std::mt19937_64& rng, const Eigen::Matrix<double, NV, 1>& wv,
                                 double p_fixed = 0.05) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::bernoulli_distribution zero(0.15), fixed(p_fixed);
  WlsProblem<NU, NV> p;
  Eigen::Matrix<double, NV, 1> row_scale;
  Eigen::Matrix<double, NU, 1> col_scale;
  for (int i = 0; i < NV; ++i) row_scale[i] = LogUniform(rng, 0.1, 10.0);
  for (int j = 0; j < NU; ++j) col_scale[j] = LogUniform(rng, 0.03, 30.0);
  for (int i = 0; i < NV; ++i) {
    for (int j = 0; j < NU; ++j) p.G(i, j) = zero(rng) ? 0.0 : row_scale[i] * col_scale[j] * normal(rng);
  }
  p.wv = wv;
  Eigen::Matrix<double, NU, 1> u_demand;
  for (int j = 0; j < NU; ++j) {
    p.wu[j] = LogUniform(rng, 0.001, 1.0);
    const double center = uni(rng), half = fixed(rng) ? 0.0 : LogUniform(rng, 0.1, 3.0);
    p.umin[j] = center - half;
    p.umax[j] = center + half;
    p.up[j] = center + 1.2 * half * uni(rng);
    u_demand[j] = center + 1.6 * std::max(half, 0.1) * uni(rng);
  }
  p.v = p.G * u_demand;
  for (int i = 0; i < NV; ++i) p.v[i] += 0.1 * row_scale[i] * normal(rng);
  p.gamma = 1e4;
  return p;
}

// Solves n random problems, checks each against the brute force and KKT.
template <int NU, int NV>
void CheckRandomProblems(int n, uint64_t seed, const Eigen::Matrix<double, NV, 1>& wv) {
  std::mt19937_64 rng(seed);
  double worst_rel = 0;
  long total_iterations = 0;
  int max_iterations = 0, n_active = 0, n_fixed = 0;
  for (int k = 0; k < n; ++k) {
    const WlsProblem<NU, NV> p = RandomProblem<NU, NV>(rng, wv);
    const WlsResult<NU> r = SolveWls(p);
    ASSERT_TRUE(r.converged) << "problem " << k;
    ASSERT_TRUE(r.u.allFinite()) << "problem " << k;
    const BruteForce<NU> bf = SolveBruteForce(p);
    const double c = Cost(p, r.u);
    const double rel = std::abs(c - bf.cost) / std::max(bf.cost, 1e-300);
    worst_rel = std::max(worst_rel, rel);
    EXPECT_LE(rel, kCostRelTol) << "problem " << k << ": cost " << c << " vs brute force " << bf.cost;
    ExpectKkt(p, r);
    total_iterations += r.iterations;
    max_iterations = std::max(max_iterations, r.iterations);
    for (int j = 0; j < NU; ++j) {
      n_fixed += p.umin[j] == p.umax[j];
      n_active += r.active[j] != 0 && p.umin[j] != p.umax[j];
    }
  }
  std::printf("[   stats  ] %dx%d: %d problems, worst relative cost difference %.3g, "
              "iterations mean %.2f max %d, active bounds %.2f per problem (+%.2f fixed)\n",
              NU, NV, n, worst_rel, double(total_iterations) / n, max_iterations,
              double(n_active) / n, double(n_fixed) / n);
}

using Problem64 = WlsProblem<6, 4>;
using Vec6 = Eigen::Matrix<double, 6, 1>;
const Eigen::Vector4d kWv64(10, 10, 0.1, 1);  // roll, pitch, yaw, thrust priorities

TEST(WlsCost, MatchesDefinition) {
  std::mt19937_64 rng(1);
  for (int k = 0; k < 20; ++k) {
    const Problem64 p = RandomProblem<6, 4>(rng, kWv64);
    const Vec6 u = Vec6::Random();
    EXPECT_NEAR(WlsCost(p, u), Cost(p, u), 1e-12 * Cost(p, u));
    const Stacked s = Stack(p);
    EXPECT_NEAR(WlsCost(p, u), (s.A * u - s.b).squaredNorm(), 1e-10 * Cost(p, u));
  }
}

TEST(Wls, RandomProblems6x4MatchBruteForce) {
  CheckRandomProblems<6, 4>(2000, 20200612, kWv64);
}

TEST(Wls, RandomProblems3x3MatchBruteForce) {  // the guidance loop's size
  CheckRandomProblems<3, 3>(1000, 33, Eigen::Vector3d(1, 1, 0.5));
}

TEST(Wls, UnconstrainedEqualsLeastSquares) {
  std::mt19937_64 rng(2);
  for (const double bound : {1e6, kInf}) {
    for (int k = 0; k < 100; ++k) {
      Problem64 p = RandomProblem<6, 4>(rng, kWv64, 0.0);
      p.umin.setConstant(-bound);
      p.umax.setConstant(bound);
      const WlsResult<6> r = SolveWls(p);
      const Stacked s = Stack(p);
      const Eigen::VectorXd u_ls = s.A.colPivHouseholderQr().solve(s.b);
      // Extended precision reference (64-bit mantissa): the double one is
      // itself only good to ~1e-11 with these weight ratios.
      using MatL = Eigen::Matrix<long double, Eigen::Dynamic, Eigen::Dynamic>;
      const MatL u_ext = s.A.cast<long double>().colPivHouseholderQr().solve(
          MatL(s.b.cast<long double>()));
      ASSERT_TRUE(r.converged);
      EXPECT_EQ(r.iterations, 1);
      EXPECT_LE((r.u - u_ls).norm(), 1e-10 * u_ls.norm()) << "bound " << bound << " problem " << k;
      EXPECT_LE((r.u - u_ext.cast<double>()).norm(), 1e-12 * u_ls.norm())
          << "bound " << bound << " problem " << k;
      for (int j = 0; j < 6; ++j) EXPECT_EQ(r.active[j], 0);
    }
  }
}

TEST(Wls, WarmStartMatchesColdStart) {
  // A slowly varying sequence, as at the controller rate: each solve is warm
  // started from the previous result.
  std::mt19937_64 rng(3);
  std::normal_distribution<double> normal(0.0, 1.0);
  long cold_total = 0, warm_total = 0, n_solves = 0;
  for (int seq = 0; seq < 20; ++seq) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64);
    const Eigen::Vector4d v0 = p.v;
    WlsResult<6> prev = SolveWls(p);
    long cold_iterations = 0, warm_iterations = 0;
    for (int step = 0; step < 200; ++step) {
      for (int i = 0; i < 4; ++i) p.v[i] = v0[i] * (1 + 0.5 * std::sin(0.03 * step + i)) + 0.01 * normal(rng);
      p.G *= 1 + 1e-3 * normal(rng);
      const WlsResult<6> cold = SolveWls(p);
      const WlsResult<6> warm = SolveWls(p, 100, &prev);
      ASSERT_TRUE(cold.converged && warm.converged);
      const double c = Cost(p, cold.u);
      EXPECT_NEAR(Cost(p, warm.u), c, kCostRelTol * c) << "sequence " << seq << " step " << step;
      // The problem is strictly convex: the minimiser is unique.
      EXPECT_LE((warm.u - cold.u).norm(), 1e-6 * (1 + cold.u.norm()));
      cold_iterations += cold.iterations;
      warm_iterations += warm.iterations;
      prev = warm;
    }
    EXPECT_LE(warm_iterations, cold_iterations) << "sequence " << seq;
    cold_total += cold_iterations;
    warm_total += warm_iterations;
    n_solves += 200;
  }
  std::printf("[   stats  ] slowly varying 6x4 sequence: iterations mean %.2f cold, %.2f warm\n",
              double(cold_total) / n_solves, double(warm_total) / n_solves);
  // Warm started from its own solution, the solver only verifies it.
  const Problem64 p = RandomProblem<6, 4>(rng, kWv64);
  const WlsResult<6> r = SolveWls(p);
  const WlsResult<6> again = SolveWls(p, 100, &r);
  EXPECT_TRUE(again.converged);
  EXPECT_EQ(again.iterations, 1);
  EXPECT_EQ(again.u, r.u);
}

TEST(Wls, WarmStartFromAnyGuessIsOptimal) {
  std::mt19937_64 rng(4);
  std::uniform_int_distribution<int> side(-1, 1);
  for (int k = 0; k < 200; ++k) {
    const Problem64 p = RandomProblem<6, 4>(rng, kWv64);
    const double best = SolveBruteForce(p).cost;
    WlsResult<6> guess;
    guess.u = 10 * Vec6::Random();  // mostly outside the bounds
    for (auto& a : guess.active) a = static_cast<int8_t>(side(rng));
    if (k % 10 == 0) guess.u[0] = NAN;  // unusable guess: falls back to the cold start
    const WlsResult<6> r = SolveWls(p, 100, &guess);
    ASSERT_TRUE(r.converged);
    EXPECT_NEAR(Cost(p, r.u), best, kCostRelTol * best) << "problem " << k;
    ExpectKkt(p, r);
  }
}

TEST(Wls, FixedInputsStayFixed) {
  std::mt19937_64 rng(5);
  for (int k = 0; k < 200; ++k) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64, 0.0);
    p.umax[0] = p.umin[0];  // e.g. a tilt servo held (TR/E variants)
    p.umin[3] = p.umax[3];
    const WlsResult<6> r = SolveWls(p);
    ASSERT_TRUE(r.converged);
    EXPECT_EQ(r.u[0], p.umin[0]);
    EXPECT_EQ(r.u[3], p.umax[3]);
    EXPECT_EQ(r.active[0], -1);
    EXPECT_EQ(r.active[3], -1);
    const double best = SolveBruteForce(p).cost;
    EXPECT_NEAR(Cost(p, r.u), best, kCostRelTol * best);
  }
  // All inputs fixed: nothing to solve.
  Problem64 p = RandomProblem<6, 4>(rng, kWv64);
  p.umax = p.umin;
  const WlsResult<6> r = SolveWls(p);
  EXPECT_TRUE(r.converged);
  EXPECT_EQ(r.u, p.umin);
}

TEST(Wls, BoundVertexOptimum) {
  // Each input drives its own objective; the demand and the preference lie
  // beyond the upper bounds, so the optimum is the vertex u = umax.
  WlsProblem<4, 4> p;
  p.G = Eigen::Vector4d(2.0, -1.0, 0.5, 3.0).asDiagonal();
  p.umin.setConstant(-1);
  p.umax = Eigen::Vector4d(1, 0.5, 2, 0.1);
  p.v = p.G * (2 * p.umax);
  p.wv = Eigen::Vector4d(10, 10, 0.1, 1);
  p.wu = Eigen::Vector4d(1, 0.1, 0.01, 0.001);
  p.up = p.umax * 3;
  p.up[3] = 0;  // the preference inside the box: starts free, must still end at the bound
  const WlsResult<4> r = SolveWls(p);
  ASSERT_TRUE(r.converged);
  EXPECT_EQ(r.u, p.umax);
  for (int j = 0; j < 4; ++j) EXPECT_EQ(r.active[j], +1);
  ExpectKkt(p, r);
  EXPECT_NEAR(Cost(p, r.u), SolveBruteForce(p).cost, 1e-12 * Cost(p, r.u));

  // Opposite corner, from inside the box with an empty working set.
  p.v = p.G * (-3 * Eigen::Vector4d::Ones());
  p.up.setZero();
  const WlsResult<4> lo = SolveWls(p);
  ASSERT_TRUE(lo.converged);
  EXPECT_EQ(lo.u, p.umin);
  EXPECT_EQ(lo.iterations, 5);  // one bound added per iteration, then the multiplier check
}

TEST(Wls, IterationCapRespectedAndReported) {
  // A cold start inside the box that must add several bounds one at a time.
  std::mt19937_64 rng(6);
  int capped = 0;
  for (int k = 0; k < 200; ++k) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64, 0.0);
    p.v *= 5;
    const WlsResult<6> full = SolveWls(p);
    ASSERT_TRUE(full.converged);
    double prev_cost = Cost(p, Vec6(0.5 * (p.umin + p.umax)));  // the cold start
    for (int cap = 0; cap < full.iterations; ++cap) {
      const WlsResult<6> r = SolveWls(p, cap);
      EXPECT_FALSE(r.converged);
      EXPECT_EQ(r.iterations, cap);
      ASSERT_TRUE(r.u.allFinite());
      EXPECT_TRUE((r.u.array() >= p.umin.array()).all() && (r.u.array() <= p.umax.array()).all());
      // Primal active set: every iterate is feasible and no worse than the last.
      const double c = Cost(p, r.u);
      EXPECT_LE(c, prev_cost * (1 + 1e-12)) << "problem " << k << " cap " << cap;
      prev_cost = c;
      ++capped;
    }
    const WlsResult<6> at_cap = SolveWls(p, full.iterations);
    EXPECT_TRUE(at_cap.converged);
    EXPECT_EQ(at_cap.u, full.u);
  }
  EXPECT_GT(capped, 400);  // the cases above did exercise the cap
}

TEST(Wls, RankDeficientEffectiveness) {
  // Duplicate columns (two actuators with the same effect), a zero row (an
  // uncontrollable axis), a zero matrix: the input weights keep the problem
  // strictly convex; u is finite and optimal.
  std::mt19937_64 rng(7);
  for (int k = 0; k < 300; ++k) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64);
    switch (k % 3) {
      case 0: p.G.col(1) = p.G.col(0); p.G.col(5) = -2 * p.G.col(4); break;
      case 1: p.G.row(2).setZero(); p.G.col(3) = p.G.col(2); break;
      case 2: p.G.setZero(); break;
    }
    const WlsResult<6> r = SolveWls(p);
    ASSERT_TRUE(r.converged);
    ASSERT_TRUE(r.u.allFinite());
    const double best = SolveBruteForce(p).cost;
    EXPECT_NEAR(Cost(p, r.u), best, kCostRelTol * best) << "problem " << k;
    ExpectKkt(p, r);
    if (k % 3 == 2) {  // no effectiveness: the clipped preferred input (~1e-11 seen, from
                       // the unreachable objective's residual |b| ~ 1e4 over wu >= 1e-3)
      for (int j = 0; j < 6; ++j) EXPECT_NEAR(r.u[j], std::clamp(p.up[j], p.umin[j], p.umax[j]), 1e-9);
    }
  }
}

TEST(Wls, ExtremeWeightRatios) {
  // The WLS-INDI schedule drives some input weights to 1e-3 while the tilt
  // effectiveness is large: a condition number ~1e8 that the normal equations
  // would square to ~1e16.
  std::mt19937_64 rng(8);
  for (int k = 0; k < 300; ++k) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64);
    p.G.col(0) *= 100;
    p.G.col(1) *= 100;
    p.wu[0] = p.wu[1] = 1e-3;
    p.wu[2] = 1.0;
    const WlsResult<6> r = SolveWls(p);
    ASSERT_TRUE(r.converged);
    const double best = SolveBruteForce(p).cost;
    EXPECT_NEAR(Cost(p, r.u), best, kCostRelTol * best) << "problem " << k;
    ExpectKkt(p, r);
  }
}

TEST(Wls, WeakInputWithNearlyReachableObjective) {
  // An input with little effectiveness and a small weight while the rest
  // reaches the objective almost exactly: the cost is ~1e-12 of |b|^2 and the
  // bound multiplier of the weak input is tiny in absolute terms but decides
  // the optimum. A tolerance scaled by |b| instead of the roundoff of the
  // multiplier stops early here (found by the random test, 7% cost excess).
  std::mt19937_64 rng(13);
  for (int k = 0; k < 300; ++k) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64, 0.0);
    p.G.col(3) *= 1e-2;
    p.wu[3] = 3e-3;
    p.v = p.G * (0.5 * (p.umin + p.umax) + 0.3 * (p.umax - p.umin).cwiseProduct(Vec6::Random()));
    const WlsResult<6> r = SolveWls(p);
    ASSERT_TRUE(r.converged);
    const double best = SolveBruteForce(p).cost;
    EXPECT_NEAR(Cost(p, r.u), best, kCostRelTol * best) << "problem " << k;
    ExpectKkt(p, r);
  }
}

TEST(Wls, SmallPreferenceMultiplierReleasesItsBound) {
  // An attitude-loop problem (gamma 1e4, Wv = (10, 10, 0.1, 1), input weights
  // ~1e-3) warm started with the left tilt at its upper bound. The objective
  // is reached either way; the bounds are decided by the input weights alone,
  // whose pull on the right elevon at its lower bound (-63 deg) is a
  // multiplier of -1.7e-5. Evaluated from u as a_j^T (b - A u), that sum of
  // terms ~1e10 is only good to ~1e-6 and was taken as zero (tolerance 6e-5):
  // the solver stopped with the elevon on its limit at 15 times the optimal
  // cost, where the optimum has it free at +0.046 rad.
  Problem64 p;
  p.G.row(0) << -53.98366838836732, -54.144665809425966, 10.794372135856234, -18.482465734593756,
      0.0, 0.0;
  p.G.row(1) << 32.66054733202402, 88.30469473691103, 21.147570800564708, -13.432472507069765,
      32.881356235377794, 32.881356235377794;
  p.G.row(2) << -19.63591694143505, 53.08985283576711, -12.714175899491025, -8.075765289098912,
      28.771278664726072, -28.771278664726072;
  p.G.row(3) << -5.326167676993048, 5.342052096961561, 1.0650005396043203, 1.8235276431850886, 0.0, 0.0;
  p.v << 12.422472749175956, -15.159995344802452, 10.41190541305805, 1.3604821324507728;
  p.wv << 10, 10, 0.1, 1;
  p.wu << 0.0011571978965574689, 0.0011571978965574689, 0.001, 0.001,
      0.00369448813663184, 0.00369448813663184;
  p.up << -1.0635790584650575, 0.5886140703475548, 0.0, 0.0, -0.1560641267343412, 0.06752923089413665;
  p.umin << -2.163136487221485, -0.5109433584088728, -2.7791628055664623, -4.3884565269970635,
      -1.2556215554907688, -1.032028197862291;
  p.umax << 0.035978370291370076, 1.6881714991039822, 4.820837194433537, 3.211543473002936,
      0.9434933020220864, 1.1670866596505642;
  p.gamma = 1e4;
  WlsResult<6> warm;
  warm.u << 0.050642804091437954, -0.08582894452779959, 1.0368363489765298, -0.4217089445993498,
      -0.053225706553976404, -0.6694717318640124;
  warm.active = {1, 0, 0, 0, 0, 0};

  const BruteForce<6> bf = SolveBruteForce(p);
  const WlsResult<6>* starts[] = {&warm, nullptr};
  for (const WlsResult<6>* start : starts) {
    const WlsResult<6> r = SolveWls(p, 100, start);
    ASSERT_TRUE(r.converged);
    EXPECT_NEAR(Cost(p, r.u), bf.cost, kCostRelTol * bf.cost) << (start ? "warm" : "cold");
    EXPECT_LE((r.u - bf.u).cwiseAbs().maxCoeff(), 1e-9) << (start ? "warm" : "cold");
    EXPECT_EQ(r.active[5], 0);
    EXPECT_NEAR(r.u[5], 0.045952307107986624, 1e-9);
    ExpectKkt(p, r);
  }
}

// The INDI attitude loop's effectiveness (tilt-rotor tailsitter, wls_alloc
// input order: tilt L/R, thrust L/R, elevon L/R) at the actuator state u0, for
// elevon pitch and yaw effectiveness gp, gy.
Eigen::Matrix<double, 4, 6> AttitudeEffectiveness(const Vec6& u0, double gp, double gy) {
  const double m = 0.4561, Ix = 0.0072, Iy = 0.0031, Iz = 0.011, arm_y = 0.16, arm_x = 0.075;
  Eigen::Matrix<double, 4, 6> G = Eigen::Matrix<double, 4, 6>::Zero();
  for (int s = 0; s < 2; ++s) {
    const double d = u0[s], T = std::max(0.0, u0[2 + s]), side = s == 0 ? 1 : -1;
    G(0, s) = -side * arm_y * T * std::sin(d) / Ix;
    G(1, s) = arm_x * T * std::cos(d) / Iy;
    G(2, s) = -side * arm_y * T * std::cos(d) / Iz;
    G(3, s) = -T * std::sin(d) / m;
    G(0, 2 + s) = side * arm_y * std::cos(d) / Ix;
    G(1, 2 + s) = arm_x * std::sin(d) / Iy;
    G(2, 2 + s) = -side * arm_y * std::sin(d) / Iz;
    G(3, 2 + s) = std::cos(d) / m;
  }
  G(1, 4) = G(1, 5) = gp;
  G(2, 4) = gy;
  G(2, 5) = -gy;
  return G;
}

TEST(Wls, AttitudeLoopSequencesMatchBruteForce) {
  // Sequences shaped like the attitude loop: increments bounded by the
  // actuator limits around a state u0 that follows the commands, tilts and
  // elevons preferring neutral, input weights 1e-3..1, pseudo-controls up to a
  // few hundred, each solve warm started from the previous one. Multipliers
  // from the input weights are ~1e-6..1e-5 against terms ~1e10 (gamma 1e4) or
  // ~1e14 (gamma 1e8, as in the PPRZ-units configuration); evaluated from u
  // with a tolerance at their roundoff, 24 (gamma 1e4) and 149 (gamma 1e8) of
  // the 900 solves each stopped with a bound that should have been released,
  // at up to 53 and 1.6e5 times the optimal cost.
  const double mt = 63 * M_PI / 180;
  Vec6 umin, umax;
  umin << -mt, -mt, 0, 0, -mt, -mt;
  umax << mt, mt, 7.6, 7.6, mt, mt;
  const double row_scale[3] = {0.1, 1, 3};
  for (const double gamma : {1e4, 1e8}) {
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    std::normal_distribution<double> normal(0.0, 1.0);
    int n = 0, bad = 0, max_iterations = 0;
    long total_iterations = 0;
    double worst_rel = 0;
    for (int seq = 0; seq < 150; ++seq) {
      Vec6 u0;
      u0 << 2 * uni(rng) - 1, 2 * uni(rng) - 1, 0.5 + 5.5 * uni(rng), 0.5 + 5.5 * uni(rng),
          2 * uni(rng) - 1, 2 * uni(rng) - 1;
      const double wt = std::pow(10, -3 * uni(rng)), we = std::pow(10, -3 * uni(rng));
      const double gp = 13 + 47 * uni(rng), gy = 15 + 25 * uni(rng);
      const double sc = row_scale[rng() % 3];
      const Eigen::Vector4d v0(100 * sc * normal(rng), 100 * sc * normal(rng), 50 * sc * normal(rng),
                               5 * sc * normal(rng));
      WlsResult<6> prev;
      for (int step = 0; step < 6; ++step) {
        Problem64 p;
        p.G = AttitudeEffectiveness(u0, gp, gy);
        p.v = v0 + Eigen::Vector4d(20 * normal(rng), 20 * normal(rng), 10 * normal(rng), normal(rng));
        p.umin = umin - u0;
        p.umax = umax - u0;
        for (int j = 0; j < 6; ++j) {
          const bool motor = j == 2 || j == 3;
          p.up[j] = std::clamp(motor ? 0.0 : -u0[j], p.umin[j], p.umax[j]);
        }
        p.wv = kWv64;
        p.wu << wt, wt, 0.001, 0.001, we, we;
        p.gamma = gamma;
        const WlsResult<6> r = SolveWls(p, 100, step > 0 ? &prev : nullptr);
        ASSERT_TRUE(r.converged) << "gamma " << gamma << " sequence " << seq << " step " << step;
        const double best = SolveBruteForce(p).cost;
        const double rel = (Cost(p, r.u) - best) / best;
        worst_rel = std::max(worst_rel, rel);
        bad += rel > kCostRelTol;
        EXPECT_LE(rel, kCostRelTol) << "gamma " << gamma << " sequence " << seq << " step " << step;
        ++n;
        total_iterations += r.iterations;
        max_iterations = std::max(max_iterations, r.iterations);
        prev = r;
        const double noise[6] = {0.02, 0.02, 0.05, 0.05, 0.02, 0.02};
        for (int j = 0; j < 6; ++j) {
          u0[j] = std::clamp(u0[j] + 0.3 * r.u[j] + noise[j] * normal(rng), umin[j], umax[j]);
        }
      }
    }
    EXPECT_EQ(bad, 0) << "gamma " << gamma;
    std::printf("[   stats  ] attitude-loop sequences, gamma %g: %d warm-started solves, worst relative cost "
                "excess %.3g, iterations mean %.2f max %d\n",
                gamma, n, worst_rel, double(total_iterations) / n, max_iterations);
  }
}

TEST(Wls, ZeroMultipliersNeitherCycleNorStopEarly) {
  // Degenerate problems: bounds placed exactly at the unconstrained minimiser
  // of one to three inputs, so that their multipliers are zero up to roundoff,
  // started from arbitrary guesses. Releasing on any negative value makes the
  // solver add and drop such a bound until the iteration cap; a tolerance on
  // the evaluation from u (roundoff ~|a_j| |A| |u|) instead hides genuinely
  // negative multipliers of the other bounds (16 of these 600 stopped early).
  std::mt19937_64 rng(14);
  std::uniform_int_distribution<int> side(-1, 1), input(0, 5), count(1, 3);
  std::normal_distribution<double> normal(0.0, 1.0);
  int max_iterations = 0;
  for (int k = 0; k < 600; ++k) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64, 0.0);
    if (k % 3 == 1) p.gamma = 1e8;
    if (k % 3 == 2) p.G.col(1) = p.G.col(0);  // two actuators with the same effect
    Problem64 free_problem = p;
    free_problem.umin.setConstant(-kInf);
    free_problem.umax.setConstant(kInf);
    const Vec6 u_free = SolveWls(free_problem).u;
    for (int d = count(rng); d > 0; --d) {
      const int j = input(rng);
      if (side(rng) >= 0) {
        p.umin[j] = u_free[j];
        p.umax[j] = std::max(p.umax[j], u_free[j] + 0.5);
      } else {
        p.umax[j] = u_free[j];
        p.umin[j] = std::min(p.umin[j], u_free[j] - 0.5);
      }
    }
    WlsResult<6> guess;
    for (int j = 0; j < 6; ++j) {
      guess.u[j] = u_free[j] + 0.5 * normal(rng);
      guess.active[j] = static_cast<int8_t>(side(rng));
    }
    const WlsResult<6> r = SolveWls(p, 100, &guess);
    ASSERT_TRUE(r.converged) << "problem " << k;
    const double best = SolveBruteForce(p).cost;
    EXPECT_NEAR(Cost(p, r.u), best, kCostRelTol * best) << "problem " << k;
    ExpectKkt(p, r);
    max_iterations = std::max(max_iterations, r.iterations);
  }
  std::printf("[   stats  ] degenerate 6x4: 600 problems, iterations max %d\n", max_iterations);
  EXPECT_LE(max_iterations, 30);
}

TEST(Wls, InfiniteBoundsMixedWithFinite) {
  std::mt19937_64 rng(9);
  for (int k = 0; k < 200; ++k) {
    Problem64 p = RandomProblem<6, 4>(rng, kWv64, 0.0);
    p.umin[k % 6] = -kInf;
    p.umax[(k + 1) % 6] = kInf;
    const WlsResult<6> r = SolveWls(p);
    ASSERT_TRUE(r.converged);
    ASSERT_TRUE(r.u.allFinite());
    const double best = SolveBruteForce(p).cost;
    EXPECT_NEAR(Cost(p, r.u), best, kCostRelTol * best) << "problem " << k;
    ExpectKkt(p, r);
  }
}

TEST(Wls, NonFiniteDataGivesFiniteFeasibleOutput) {
  std::mt19937_64 rng(10);
  const Problem64 good = RandomProblem<6, 4>(rng, kWv64, 0.0);
  const WlsResult<6> prev = SolveWls(good);
  for (int k = 0; k < 5; ++k) {
    Problem64 p = good;
    switch (k) {
      case 0: p.v[1] = NAN; break;
      case 1: p.G(2, 3) = NAN; break;
      case 2: p.G(0, 0) = kInf; break;
      case 3: p.up[4] = NAN; break;
      case 4: p.wu[2] = NAN; break;
    }
    for (const WlsResult<6>* warm : {static_cast<const WlsResult<6>*>(nullptr), &prev}) {
      const WlsResult<6> r = SolveWls(p, 100, warm);
      EXPECT_FALSE(r.converged) << "case " << k;
      EXPECT_EQ(r.iterations, 0) << "case " << k;
      ASSERT_TRUE(r.u.allFinite()) << "case " << k;
      EXPECT_TRUE((r.u.array() >= p.umin.array()).all() && (r.u.array() <= p.umax.array()).all());
    }
  }
}

TEST(Wls, DeterministicAndPermutationEquivariant) {
  // Reordering the inputs reorders the solution: the allocation does not
  // depend on where an actuator sits in the vector.
  std::mt19937_64 rng(11);
  Eigen::PermutationMatrix<6> perm;
  perm.indices() << 3, 0, 5, 1, 4, 2;
  for (int k = 0; k < 100; ++k) {
    const Problem64 p = RandomProblem<6, 4>(rng, kWv64);
    const WlsResult<6> r = SolveWls(p);
    const WlsResult<6> again = SolveWls(p);
    EXPECT_EQ(r.u, again.u);
    EXPECT_EQ(r.iterations, again.iterations);
    Problem64 q = p;
    q.G = p.G * perm.transpose();
    q.wu = perm * p.wu;
    q.up = perm * p.up;
    q.umin = perm * p.umin;
    q.umax = perm * p.umax;
    const WlsResult<6> rq = SolveWls(q);
    ASSERT_TRUE(rq.converged);
    EXPECT_LE((rq.u - perm * r.u).norm(), 1e-8 * (1 + r.u.norm())) << "problem " << k;
  }
}

#ifdef TILTSITTER_WLS_COUNT_MALLOC
TEST(Wls, NoHeapAllocation) {
  std::mt19937_64 rng(12);
  std::vector<Problem64> problems;
  for (int k = 0; k < 100; ++k) problems.push_back(RandomProblem<6, 4>(rng, kWv64));
  std::vector<WlsResult<6>> results(problems.size());
  WlsProblem<3, 3> small = RandomProblem<3, 3>(rng, Eigen::Vector3d(1, 1, 1));
  WlsResult<3> small_result;
  // Sanity check of the counter itself.
  g_allocations = 0;
  g_count_allocations = true;
  void* volatile probe = std::malloc(16);
  g_count_allocations = false;
  std::free(probe);
  ASSERT_EQ(g_allocations, 1);

  g_allocations = 0;
  g_count_allocations = true;
  for (size_t k = 0; k < problems.size(); ++k) {
    results[k] = SolveWls(problems[k]);
    results[k] = SolveWls(problems[k], 100, &results[k]);
  }
  small_result = SolveWls(small);
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, 0);
  for (const auto& r : results) EXPECT_TRUE(r.converged);
  EXPECT_TRUE(small_result.converged);
}
#endif

}  // namespace
}  // namespace tiltsitter
