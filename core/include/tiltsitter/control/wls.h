// Weighted-least-squares control allocation with box bounds (the allocator of
// both INDI loops):
//
//   min_u  ||Wu (u - up)||^2 + gamma ||Wv (G u - v)||^2   s.t.  umin <= u <= umax
//
// solved by the primal active-set method (Harkegard 2002, Smeur et al. 2020;
// the algorithm of Paparazzi's wls_alloc.c). The cost is written as one least
// squares ||A u - b||^2 with
//   A = [sqrt(gamma) diag(wv) G ; diag(wu)]   ((NV + NU) x NU)
//   b = [sqrt(gamma) diag(wv) v ; diag(wu) up]
// Starting from a feasible u, each iteration solves the least squares with the
// bounded inputs of the working set held at their bound (Givens QR of the free
// columns of the stacked A, rows in decreasing magnitude, plus one refinement
// step; no normal equations, which would square gamma's weight ratio); it
// steps towards that minimiser until the first bound is hit
// (added to the working set), or, when the full step is feasible, checks the
// Lagrange multipliers of the working set and drops the most negative one.
// The multipliers come from the same rotations applied to the bounded columns
// (backward stable, see below), and a bound released in vain is held (Lawson &
// Hanson's safeguard against cycling).
// All storage is fixed-size: no heap allocation, runs at the controller rate.
#pragma once

#include <Eigen/Core>

#include <algorithm>
#include <array>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <limits>

namespace tiltsitter {

template <int NU, int NV>
struct WlsProblem {
  Eigen::Matrix<double, NV, NU> G;          // control effectiveness (NV x NU)
  Eigen::Matrix<double, NV, 1> v;           // objective, pseudo-control (NV)
  Eigen::Matrix<double, NV, 1> wv;          // diagonal of Wv, objective priorities, > 0 (NV)
  Eigen::Matrix<double, NU, 1> wu;          // diagonal of Wu, input weights, > 0 (NU)
  Eigen::Matrix<double, NU, 1> up;          // preferred input (NU)
  Eigen::Matrix<double, NU, 1> umin, umax;  // box bounds, umin <= umax; umin == umax fixes
                                            // the input; +-inf allowed (unbounded) (NU)
  double gamma = 1e4;                       // -, weight of the objective vs the input term, > 0
};

template <int NU>
struct WlsResult {
  // Solution, always inside the bounds (NU).
  Eigen::Matrix<double, NU, 1> u = Eigen::Matrix<double, NU, 1>::Zero();
  std::array<int8_t, NU> active{};  // -1 at lower bound, +1 at upper bound, 0 free;
                                    // a fixed input (umin == umax) reports -1
  int iterations = 0;               // subproblem solves done
  bool converged = false;           // false when the iteration cap was hit (u is then the
                                    // last feasible iterate) or the data was not finite
};

namespace wls_internal {

// A negative multiplier smaller than this many roundoff units of its own
// evaluation is taken as zero rather than as a reason to release the bound.
// The unit is the backward error of the multiplier as SolveWls computes it,
// eps (|t_j| |rhs| + |r| (|a_j| + sum_k |y_k| |a_k|)) (see there). Against
// binary128 references the error of multipliers near zero stayed below 1 unit
// on attitude-loop problems and below 6 on degenerate ones (bounds placed at
// the unconstrained minimiser, where the multipliers are zero); 16 leaves a
// margin. A bound wrongly released anyway is caught by the hold in SolveWls.
// (With the attitude loop's weights the multipliers that the input weights
// produce are ~1e-6..1e-5 against a unit ~1e-13.)
inline constexpr double kMultiplierTol = 16 * std::numeric_limits<double>::epsilon();

template <int NU, int NV>
bool IsFinite(const WlsProblem<NU, NV>& p) {
  return p.G.allFinite() && p.v.allFinite() && p.wv.allFinite() && p.wu.allFinite() &&
         p.up.allFinite() && std::isfinite(p.gamma) && !p.umin.hasNaN() && !p.umax.hasNaN();
}

// The conditions the caller guarantees (checked by assert only: callers are internal).
template <int NU, int NV>
bool IsValid(const WlsProblem<NU, NV>& p) {
  if (!(p.gamma > 0) || !(p.wv.array() > 0).all() || !(p.wu.array() > 0).all()) return false;
  for (int j = 0; j < NU; ++j) {
    if (!(p.umin[j] <= p.umax[j]) || p.umin[j] == INFINITY || p.umax[j] == -INFINITY) return false;
  }
  return true;
}

}  // namespace wls_internal

// Cost ||Wu (u - up)||^2 + gamma ||Wv (G u - v)||^2 of u (NU) for problem p.
template <int NU, int NV>
double WlsCost(const WlsProblem<NU, NV>& p, const Eigen::Matrix<double, NU, 1>& u) {
  return p.gamma * (p.wv.cwiseProduct(p.G * u - p.v)).squaredNorm() +
         (p.wu.cwiseProduct(u - p.up)).squaredNorm();
}

// Solves the bounded WLS problem p with at most max_iterations subproblem solves.
// `warm` (optional): previous result used as the start (u clipped into the
// bounds, its active set reused) -- the firmware's warm start. Without it the
// start is, as in the firmware, the middle of the box with an empty working set.
// Non-finite data: returns that start point (finite where the bounds are) with
// converged = false and 0 iterations.
template <int NU, int NV>
WlsResult<NU> SolveWls(const WlsProblem<NU, NV>& p, int max_iterations = 100,
                       const WlsResult<NU>* warm = nullptr) {
  constexpr int NR = NV + NU;
  using VecU = Eigen::Matrix<double, NU, 1>;
  using VecR = Eigen::Matrix<double, NR, 1>;
  using MatA = Eigen::Matrix<double, NR, NU>;

  WlsResult<NU> r;
  VecU& u = r.u;
  std::array<int8_t, NU>& w = r.active;  // the working set
  std::array<bool, NU> fixed{};

  // Start point: feasible, working-set inputs exactly at their bound.
  const bool use_warm = warm != nullptr && warm->u.allFinite();
  for (int j = 0; j < NU; ++j) {
    fixed[j] = p.umin[j] == p.umax[j];
    double start = use_warm ? warm->u[j] : 0.5 * (p.umin[j] + p.umax[j]);
    if (!std::isfinite(start)) start = p.up[j];  // a half-infinite box
    if (!std::isfinite(start)) start = 0.0;      // only with non-finite data
    int8_t side = use_warm ? warm->active[j] : 0;
    if (use_warm && start <= p.umin[j]) side = -1;
    if (use_warm && start >= p.umax[j]) side = +1;
    if (fixed[j]) side = -1;
    const double bound = side < 0 ? p.umin[j] : p.umax[j];
    if (side == 0 || !std::isfinite(bound)) {  // free (an infinite bound is no constraint)
      w[j] = 0;
      u[j] = std::clamp(start, p.umin[j], p.umax[j]);
    } else {
      w[j] = side < 0 ? -1 : +1;
      u[j] = bound;
    }
  }
  if (!wls_internal::IsFinite(p)) return r;
  assert(wls_internal::IsValid(p) && "WlsProblem: gamma, wv, wu > 0 and umin <= umax");

  // Stacked least squares ||A u - b||^2.
  MatA A;
  VecR b;
  const double sg = std::sqrt(p.gamma);
  A.template topRows<NV>() = (sg * p.wv).asDiagonal() * p.G;
  A.template bottomRows<NU>() = p.wu.asDiagonal();
  b.template head<NV>() = sg * p.wv.cwiseProduct(p.v);
  b.template tail<NU>() = p.wu.cwiseProduct(p.up);

  // Column norms of A, for the multipliers' roundoff scale.
  VecU a_norm;
  for (int j = 0; j < NU; ++j) a_norm[j] = A.col(j).norm();

  std::array<int, NU> col;  // the sweep's columns: the free inputs F, then the bounded ones
  std::array<int, NR> order;
  Eigen::Matrix<double, NR, NU> rows;
  VecR rhs, row_size;
  Eigen::Matrix<double, NU, NU> R;
  VecU z;
  VecU target;
  VecU lambda, y_col;  // per bounded column (col[nf + m]): multiplier; scratch A_F^+ a_j
  // Anti-cycling (the safeguard of Lawson & Hanson's NNLS): releasing a bound
  // with a negative multiplier moves u_j into the box in exact arithmetic (the
  // step's j-th entry is -lambda_j (H_SS^-1)_jj, H the Hessian on the new free
  // set S). A bound put straight back with u unchanged had a multiplier that is
  // zero within roundoff; released again, it would repeat the same iterations
  // bit for bit, so it is held until u moves.
  int released = -1;
  std::array<bool, NU> held{};
  for (int it = 0; it < max_iterations; ++it) {
    r.iterations = it + 1;
    // Subproblem: minimise over the free inputs F, the working set held at its
    // bounds: min ||A_F x - (b - A_W u_W)||. Givens QR: the rows of A_F are
    // rotated one by one into the triangular factor R, in decreasing order of
    // magnitude (heavily weighted rows first keeps the solve accurate across
    // gamma's weight ratios, Cox & Higham 1998). The Wu row of a bounded input
    // has no entry in F and drops out; A_F has full column rank (its Wu rows are
    // diag(wu_F) > 0), so R is invertible whatever G is. No normal equations are
    // formed (they would square the weight ratio).
    // The same rotations are applied to the columns of the bounded (not fixed)
    // inputs, which follow F in the sweep: with Q^T [A_F a_j rhs] =
    // [R s_j z ; 0 t_j beta], the multiplier of bound j at the subproblem's
    // minimiser is a_j^T (b - A u) = t_j^T beta, the dot product of what is
    // left of the rows after the sweep. Evaluated as a_j^T (b - A u) at the
    // computed u instead, it cancels terms of size |a_j| |A| |u| (~1e10 for
    // gamma = 1e4 and G ~ 100) down to multipliers ~1e-6 (the input weights'
    // pull), and u's last bit alone moves it by |a_j^T A_F| eps |u| ~ 1e-6: the
    // sign of such multipliers was noise. The rotated form never uses u_F and
    // is backward stable: exact for data perturbed by a few eps, each column by
    // eps times its norm and the rhs by eps times the magnitude of its terms.
    int nf = 0;
    for (int j = 0; j < NU; ++j) {
      if (w[j] == 0) col[nf++] = j;
    }
    int nc = nf;
    for (int j = 0; j < NU; ++j) {
      if (w[j] != 0 && !fixed[j]) col[nc++] = j;
    }
    const int nb = nc - nf;
    int nrows = 0;
    for (int i = 0; i < NV; ++i) {
      double beta = b[i], size = 0;
      for (int j = 0; j < NU; ++j) {
        if (w[j] != 0) beta -= A(i, j) * u[j];
      }
      for (int k = 0; k < nc; ++k) rows(nrows, k) = A(i, col[k]);
      for (int k = 0; k < nf; ++k) size = std::max(size, std::abs(rows(nrows, k)));
      rhs[nrows] = beta;
      row_size[nrows] = size;
      order[nrows] = nrows;
      ++nrows;
    }
    for (int k = 0; k < nf; ++k) {
      rows.row(nrows).setZero();
      rows(nrows, k) = A(NV + col[k], col[k]);
      rhs[nrows] = b[NV + col[k]];
      row_size[nrows] = std::abs(rows(nrows, k));
      order[nrows] = nrows;
      ++nrows;
    }
    std::sort(order.begin(), order.begin() + nrows, [&](int i, int k) {
      return row_size[i] > row_size[k] || (row_size[i] == row_size[k] && i < k);
    });
    R.setZero();
    z.setZero();
    for (int o = 0; o < nrows; ++o) {
      const int i = order[o];
      double beta = rhs[i];
      for (int k = 0; k < nf; ++k) {
        const double ak = rows(i, k);
        if (ak == 0.0) continue;
        const double rho = std::sqrt(R(k, k) * R(k, k) + ak * ak);  // entries are finite and far from overflow
        const double c = R(k, k) / rho, sn = ak / rho;
        R(k, k) = rho;
        for (int l = k + 1; l < nc; ++l) {
          const double rk = R(k, l);
          R(k, l) = c * rk + sn * rows(i, l);
          rows(i, l) = c * rows(i, l) - sn * rk;
        }
        const double zk = z[k];
        z[k] = c * zk + sn * beta;
        beta = c * beta - sn * zk;
      }
      rhs[i] = beta;  // what is left of the row: rows(i, nf..nc-1) and beta are a tail row
    }
    target = u;
    for (int k = nf - 1; k >= 0; --k) {
      double acc = z[k];
      for (int l = k + 1; l < nf; ++l) acc -= R(k, l) * target[col[l]];
      target[col[k]] = acc / R(k, k);
    }
    // One step of refinement by the corrected seminormal equations (Bjorck):
    // R^T R d = A_F^T (b - A target). Rows of bounded inputs' Wu entries have no
    // entry in F, so the full residual can be used.
    {
      const VecR res = b - A * target;
      std::array<double, NU> y{};
      for (int k = 0; k < nf; ++k) {
        double acc = A.col(col[k]).dot(res);
        for (int l = 0; l < k; ++l) acc -= R(l, k) * y[l];
        y[k] = acc / R(k, k);
      }
      for (int k = nf - 1; k >= 0; --k) {
        double acc = y[k];
        for (int l = k + 1; l < nf; ++l) acc -= R(k, l) * y[l];
        y[k] = acc / R(k, k);
      }
      for (int k = 0; k < nf; ++k) target[col[k]] += y[k];
    }

    if (!target.allFinite()) break;  // degenerate data (e.g. a zero weight without asserts)

    // Step towards the subspace minimiser; stop at the first bound on the way.
    double alpha = 1.0;
    int blocking = -1;
    for (int j = 0; j < NU; ++j) {
      if (w[j] != 0) {
        target[j] = u[j];
        continue;
      }
      // u is inside the box, so a target outside it means a step towards that bound.
      double a = 1.0;
      if (target[j] > p.umax[j]) a = (p.umax[j] - u[j]) / (target[j] - u[j]);
      if (target[j] < p.umin[j]) a = (p.umin[j] - u[j]) / (target[j] - u[j]);
      if (a < alpha) {
        alpha = a;
        blocking = j;
      }
    }
    bool moved = false;
    if (blocking >= 0) {
      for (int j = 0; j < NU; ++j) {
        if (w[j] != 0) continue;
        const double next = std::clamp(u[j] + alpha * (target[j] - u[j]), p.umin[j], p.umax[j]);
        moved |= next != u[j];
        u[j] = next;
      }
      w[blocking] = target[blocking] > p.umax[blocking] ? +1 : -1;
      u[blocking] = w[blocking] > 0 ? p.umax[blocking] : p.umin[blocking];
      if (moved) {
        held.fill(false);
        released = -1;
      } else if (blocking == released) {
        held[blocking] = true;  // freeing it pushed u_j out of the box: its multiplier is >= 0
        released = -1;
      }
      continue;
    }

    // Full step: u is the minimiser on the current working set. The multiplier
    // of a bound is the cost gradient pushing u_j against it; optimal when all >= 0.
    for (int j = 0; j < NU; ++j) {
      if (w[j] != 0) continue;
      const double next = std::clamp(target[j], p.umin[j], p.umax[j]);
      moved |= next != u[j];
      u[j] = next;
    }
    if (moved) {
      held.fill(false);
      released = -1;
    }
    // Multipliers from the tail rows: those of the sweep, and the Wu row of
    // each bounded input, whose only entry is in its own column (t = wu_j,
    // beta = wu_j (up_j - u_j)).
    bool any_negative = false;
    for (int m = 0; m < nb; ++m) {
      const int j = col[nf + m];
      const double t = A(NV + j, j);
      double lam = t * (b[NV + j] - t * u[j]);
      for (int i = 0; i < nrows; ++i) lam += rows(i, nf + m) * rhs[i];
      lambda[m] = w[j] * lam;  // lower: +grad_j, upper: -grad_j
      any_negative |= lambda[m] < 0 && !held[j];
    }
    int drop = -1;
    if (any_negative) {
      // Roundoff scale of a multiplier (the tolerance below which it counts as
      // zero): eps |t_j| |rhs| from forming the right-hand side (|rhs| summed
      // from the magnitudes of its terms), and eps |r| (|a_j| + sum_k |y_k| |a_k|)
      // from perturbing each column by eps times its norm, where r is the
      // residual and y = A_F^+ a_j = R^-1 s_j the coefficients of a_j on F.
      double res_sq = 0, rhs_sq = 0;
      for (int i = 0; i < nrows; ++i) res_sq += rhs[i] * rhs[i];
      for (int i = 0; i < NV; ++i) {
        double mag = std::abs(b[i]);
        for (int j = 0; j < NU; ++j) {
          if (w[j] != 0) mag += std::abs(A(i, j) * u[j]);
        }
        rhs_sq += mag * mag;
      }
      for (int k = 0; k < nf; ++k) rhs_sq += b[NV + col[k]] * b[NV + col[k]];
      for (int m = 0; m < nb; ++m) {
        const int j = col[nf + m];
        const double beta = b[NV + j] - A(NV + j, j) * u[j];
        const double mag = std::abs(b[NV + j]) + std::abs(A(NV + j, j) * u[j]);
        res_sq += beta * beta;
        rhs_sq += mag * mag;
      }
      const double res_norm = std::sqrt(res_sq), rhs_norm = std::sqrt(rhs_sq);
      double most_negative = 0.0;
      for (int m = 0; m < nb; ++m) {
        const int j = col[nf + m];
        if (held[j] || !(lambda[m] < most_negative)) continue;
        double tail_sq = A(NV + j, j) * A(NV + j, j);
        for (int i = 0; i < nrows; ++i) tail_sq += rows(i, nf + m) * rows(i, nf + m);
        double col_scale = a_norm[j];
        for (int k = nf - 1; k >= 0; --k) {
          double acc = R(k, nf + m);
          for (int l = k + 1; l < nf; ++l) acc -= R(k, l) * y_col[l];
          y_col[k] = acc / R(k, k);
          col_scale += std::abs(y_col[k]) * a_norm[col[k]];
        }
        const double tol =
            wls_internal::kMultiplierTol * (col_scale * res_norm + std::sqrt(tail_sq) * rhs_norm);
        if (lambda[m] < -tol) {
          most_negative = lambda[m];
          drop = j;
        }
      }
    }
    if (drop < 0) {
      r.converged = true;
      break;
    }
    w[drop] = 0;
    released = drop;
  }
  return r;
}

}  // namespace tiltsitter
