// min 1/2 u^T H u - g^T u  s.t.  lb <= u <= ub, for a symmetric positive definite H: the unconstrained
// minimiser (one Cholesky solve) when it is inside the bounds, else a primal active-set method from u = 0
// (feasible: the IK's bounds always hold 0). The solution is unique, so it is the one DAQP finds.
#pragma once

#include <cmath>
#include <vector>

#include "kinematics.hpp"  // clip

namespace walker {

// Solve H x = g for the rows/columns in `idx` (x elsewhere untouched); false if H is not positive definite
// there.
inline bool cholesky_solve(const std::vector<double>& H, int n, const std::vector<int>& idx,
                           const std::vector<double>& rhs, std::vector<double>& x) {
  const int m = static_cast<int>(idx.size());
  std::vector<double> L(m * m, 0.0), y(m);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j <= i; ++j) {
      double s = H[idx[i] * n + idx[j]];
      for (int k = 0; k < j; ++k) s -= L[i * m + k] * L[j * m + k];
      if (i == j) {
        if (!(s > 0.0)) return false;
        L[i * m + i] = std::sqrt(s);
      } else {
        L[i * m + j] = s / L[j * m + j];
      }
    }
  }
  for (int i = 0; i < m; ++i) {
    double s = rhs[i];
    for (int k = 0; k < i; ++k) s -= L[i * m + k] * y[k];
    y[i] = s / L[i * m + i];
  }
  for (int i = m - 1; i >= 0; --i) {
    double s = y[i];
    for (int k = i + 1; k < m; ++k) s -= L[k * m + i] * x[idx[k]];
    x[idx[i]] = s / L[i * m + i];
  }
  return true;
}

// Returns true if a bound is active at the solution (the unconstrained minimiser left the box). A problem with
// a non-finite entry has no solution: the step is NaN (and reported bounded), as the Python IK's is, so that
// the NaN reaches the servo targets and the closed loop ends the run as diverged.
inline bool box_qp(const std::vector<double>& H, const std::vector<double>& g, const std::vector<double>& lb,
                   const std::vector<double>& ub, std::vector<double>& u, int n) {
  bool finite = true;
  for (int i = 0; i < n * n && finite; ++i) finite = std::isfinite(H[i]);
  for (int i = 0; i < n && finite; ++i) finite = std::isfinite(g[i]);
  if (!finite) {
    for (int i = 0; i < n; ++i) u[i] = std::nan("");
    return true;
  }
  std::vector<int> all(n);
  for (int i = 0; i < n; ++i) all[i] = i;
  bool ok = cholesky_solve(H, n, all, g, u);
  if (ok) {
    bool inside = true;
    for (int i = 0; i < n && inside; ++i) inside = u[i] >= lb[i] && u[i] <= ub[i];
    if (inside) return false;
  }
  // active set: state[i] = 0 free, -1 at lower, +1 at upper
  std::vector<int> state(n, 0);
  std::vector<double> x(n, 0.0), xf(n), rhs;
  for (int i = 0; i < n; ++i) x[i] = clip(0.0, lb[i], ub[i]);
  for (int it = 0; it < 10 * n + 10; ++it) {
    std::vector<int> free;
    for (int i = 0; i < n; ++i)
      if (state[i] == 0) free.push_back(i);
    rhs.assign(free.size(), 0.0);
    for (size_t a = 0; a < free.size(); ++a) {
      double s = g[free[a]];
      for (int j = 0; j < n; ++j)
        if (state[j] != 0) s -= H[free[a] * n + j] * x[j];
      rhs[a] = s;
    }
    xf = x;
    if (!cholesky_solve(H, n, free, rhs, xf)) break;
    // step towards the equality-constrained minimiser, stopping at the first bound it crosses
    double alpha = 1.0;
    int block = -1, side = 0;
    for (int i : free) {
      const double d = xf[i] - x[i];
      if (d < 0 && xf[i] < lb[i]) {
        const double a = (lb[i] - x[i]) / d;
        if (a < alpha) alpha = a, block = i, side = -1;
      } else if (d > 0 && xf[i] > ub[i]) {
        const double a = (ub[i] - x[i]) / d;
        if (a < alpha) alpha = a, block = i, side = 1;
      }
    }
    for (int i : free) x[i] += alpha * (xf[i] - x[i]);
    if (block >= 0) {
      x[block] = side < 0 ? lb[block] : ub[block];
      state[block] = side;
      continue;
    }
    // at the minimiser of the current face: release the bound whose multiplier has the wrong sign
    int release = -1;
    double worst = -1e-14;  // a multiplier this close to zero is zero: no cycling on rounding
    for (int i = 0; i < n; ++i) {
      if (state[i] == 0) continue;
      double grad = -g[i];
      for (int j = 0; j < n; ++j) grad += H[i * n + j] * x[j];
      const double lambda = state[i] < 0 ? grad : -grad;  // >= 0 at the optimum
      if (lambda < worst) worst = lambda, release = i;
    }
    if (release < 0) break;
    state[release] = 0;
  }
  for (int i = 0; i < n; ++i) u[i] = clip(x[i], lb[i], ub[i]);
  return true;
}

}  // namespace walker
