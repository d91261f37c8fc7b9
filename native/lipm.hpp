// The LIPM pattern's arithmetic of one control tick, for P planes at once: the delayed observer's correction
// and prediction (walker/control/delayed_observer.py) and the preview control law (eq. 6,
// walker/lipm/preview.py) over the reference window of the LIPM body (walker/control/walking_controller.py,
// ``window``). States are (3, P) row-major arrays, rows (c, dc/dt, p), columns the planes.
//
// The Python classes compute the same formulas with numpy, whose matrix products go to BLAS (fused multiply-adds,
// its own summation order); here every sum runs in index order without fused operations, so the two agree to
// rounding (about 1e-16 relative), not bit for bit. Nothing here keeps state between calls: the observer's state
// and its buffers of past inputs live in the Python object, which passes them in.
#pragma once

#include <vector>

namespace walker::lipm {

// out (3, P) = A (3, 3) x (3, P); out must not alias x
inline void mul_state(const double* A, const double* x, int P, double* out) {
  for (int i = 0; i < 3; ++i)
    for (int p = 0; p < P; ++p)
      out[i * P + p] = A[3 * i] * x[p] + A[3 * i + 1] * x[P + p] + A[3 * i + 2] * x[2 * P + p];
}

// The observer of measurements d >= 1 frames old (a Smith predictor; delayed_observer.py):
//   e = L delta,  x_obs(k - d + 1) = A0 x_obs(k - d) + e + b u(k - d),
//   x_hat(k) = the prediction through u(k - d + 1 .. k - 1),  e_now = A0^(d - 1) e.
// b u = (0, 0, dt u): the buffers hold dt u (and u) of the last d inputs, oldest first.
struct Observer {
  double A0[9];
  double A_pred[9];  // A0^(d - 1)
  double L[6];       // (3, 2)
  double dt;

  // delta (2, P); x_obs (3, P); dt_inputs (d, P). Writes e, x_obs_next, x_hat (3, P each) and, if not null,
  // e_now (3, P).
  void correct(const double* delta, const double* x_obs, const double* dt_inputs, int d, int P, double* e,
               double* x_obs_next, double* x_hat, double* e_now) const {
    for (int i = 0; i < 3; ++i)
      for (int p = 0; p < P; ++p) e[i * P + p] = L[2 * i] * delta[p] + L[2 * i + 1] * delta[P + p];
    mul_state(A0, x_obs, P, x_obs_next);
    for (int i = 0; i < 3 * P; ++i) x_obs_next[i] += e[i];
    for (int p = 0; p < P; ++p) x_obs_next[2 * P + p] += dt_inputs[p];
    std::vector<double> x(x_obs_next, x_obs_next + 3 * P), next(3 * P);
    for (int j = 1; j < d; ++j) {
      mul_state(A0, x.data(), P, next.data());
      for (int p = 0; p < P; ++p) next[2 * P + p] += dt_inputs[j * P + p];
      x.swap(next);
    }
    for (int i = 0; i < 3 * P; ++i) x_hat[i] = x[i];
    if (e_now) mul_state(A_pred, e, P, e_now);
  }

  // x_next = A0 x_hat + b u; shifts the buffers (d, P) by one input and appends u and dt u.
  void advance(const double* x_hat, const double* u, int d, int P, double* inputs, double* dt_inputs,
               double* x_next) const {
    mul_state(A0, x_hat, P, x_next);
    for (int j = 0; j + 1 < d; ++j)
      for (int p = 0; p < P; ++p) {
        inputs[j * P + p] = inputs[(j + 1) * P + p];
        dt_inputs[j * P + p] = dt_inputs[(j + 1) * P + p];
      }
    for (int p = 0; p < P; ++p) {
      const double dt_u = dt * u[p];
      x_next[2 * P + p] += dt_u;
      inputs[(d - 1) * P + p] = u[p];
      dt_inputs[(d - 1) * P + p] = dt_u;
    }
  }
};

// The observer's delta (2, 2) (rows CoM, ZMP; columns x, y) of whole-body measurements of a LIPM body that
// carries the feet as point masses m_f (walker/control/foot_masses.py): the body's CoM (m c - m_f (l + r)) / m_b
// and ZMP (D p - S) / (m_b g) from the whole-body CoM c and ZMP p (their first two entries), the feet's positions
// feet (2, 3) (left, right) and the terms D, S (2) of the measurement's frame, less x_obs's (3, 2) CoM and ZMP.
inline void body_error(const double* c, const double* p, const double* feet, const double* S, double D, double m,
                       double m_f, double m_b, double g, const double* x_obs, double* delta) {
  const double w = m_b * g;
  for (int k = 0; k < 2; ++k) {
    delta[k] = (m * c[k] - m_f * (0.0 + feet[k] + feet[3 + k])) / m_b - x_obs[k];
    delta[2 + k] = (D * p[k] - S[k]) / w - x_obs[4 + k];
  }
}

// The preview law u(k) = -GI sum_{i<=k} [p(i) - p_ref(i)] - Gx x(k) - sum_j Gd(j) p_ref(k + 1 + j), j = 0 .. N.
struct Preview {
  double GI;
  double Gx[3];
  std::vector<double> Gd;  // (N + 1)

  // The window p_ref(k .. k + 1 + N) is rows k .. k + N + 1 of ref (n, P), k clamped to n - N - 2 as the
  // controller's window does; with scale > 0 the LIPM body's reference (D ref - S) / scale of those rows (D (n,),
  // S (n, P); scale = m_body g), else ref itself. Writes u (P) and the new integral (P).
  void step(const double* x, const double* integral, const double* ref, const double* D, const double* S, long n,
            long k, double scale, int P, double* u, double* integral_next) const {
    const long N = static_cast<long>(Gd.size()) - 1;
    if (k > n - N - 2) k = n - N - 2;
    auto window = [&](long row, int p) {
      const long i = (k + row) * P + p;
      return scale > 0.0 ? (D[k + row] * ref[i] - S[i]) / scale : ref[i];
    };
    for (int p = 0; p < P; ++p) {
      const double I = integral[p] + (x[2 * P + p] - window(0, p));
      const double gx = Gx[0] * x[p] + Gx[1] * x[P + p] + Gx[2] * x[2 * P + p];
      double gd = 0.0;
      for (long j = 0; j <= N; ++j) gd += Gd[j] * window(j + 1, p);
      u[p] = -GI * I - gx - gd;
      integral_next[p] = I;
    }
  }
};

}  // namespace walker::lipm
