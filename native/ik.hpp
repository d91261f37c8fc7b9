// The whole-body IK's solve loop (walker/kinematics/ik.py, WholeBodyIK.solve) on the native kinematics: the
// same tasks, weights, reduced variables, damping, bounds and stopping rule. The Python class builds every map
// (couplings, held joints, limits, posture rows) and hands them over; this file only iterates.
#pragma once

#include <vector>

#include "boxqp.hpp"
#include "kinematics.hpp"

namespace walker {

struct IKMaps {
  std::vector<int> cols;                      // v index of each reduced variable
  std::vector<std::pair<int, int>> dep_pairs; // (reduced column, full column) of each coupled follower
  std::vector<int> expand_from;               // nv: reduced index each velocity copies (n_reduced: zero)
  std::vector<int> held;                      // joint indices held at held_value
  std::vector<double> held_value;
  std::vector<int> reps;                      // joint index of each free group's representative
  std::vector<double> lo, hi;                 // its limits
  std::vector<int> dependents, dep_rep;       // coupled followers and their representatives (joint indices)
  std::vector<int> posture_q;                 // configuration index of each posture joint
  std::vector<double> posture_target;
  std::vector<int> posture_red;               // reduced index of each posture row ("task" mode; else empty)
  std::vector<double> row_scale, row_scale_yaw_free;  // 18
  double weight_posture = 0.0, damping = 0.0, lm_damping = 0.0;
  double tol_p = 1e-6, tol_r = 1e-6, max_joint_step = 0.5;
  int fid_l = 0, fid_r = 0, fid_t = 0;
};

struct IKGoal {
  Vec3 com, p_left, p_right;
  Mat3 R_left, R_right, R_torso;
  bool torso_free_yaw = true;
};

struct IKOutcome {
  std::vector<double> q;
  double e[18];
  int taken = 0, constrained = 0;
  bool converged = false;
};

class NativeIK {
 public:
  NativeIK(Model model, IKMaps maps)
      : model_(std::move(model)), maps_(std::move(maps)), data_(model_), n_red_(static_cast<int>(maps_.cols.size())) {
    model_.finish();
    const int nv = model_.nv;
    A_.assign(18 * nv, 0.0);
    J6_.assign(6 * nv, 0.0);
    Ar_.assign(18 * n_red_, 0.0);
  }

  const Model& model() const { return model_; }
  const Data& data() const { return data_; }
  int n_posture() const { return static_cast<int>(maps_.posture_q.size()); }

  // The posture joints' errors posture_target - q at configuration q (WholeBodyIK._posture_errors).
  void posture_errors(const double* q, double* out) const {
    for (size_t k = 0; k < maps_.posture_q.size(); ++k) out[k] = maps_.posture_target[k] - q[maps_.posture_q[k]];
  }

  // Pinocchio's integrate on the free flyer (M * exp6(v), quaternion sign kept, first-order normalised) and
  // q + v on one-dof joints.
  void integrate(const double* q, const double* v, double* out) const {
    for (int i = 0; i < model_.nq; ++i) out[i] = q[i];
    for (size_t j = 1; j < model_.joints.size(); ++j) {
      const Joint& J = model_.joints[j];
      if (J.type != kFreeFlyer) {
        out[J.iq] = q[J.iq] + v[J.iv];
        continue;
      }
      const double* c = q + J.iq;
      const Mat3 R0 = matrix_from_quat(c[3], c[4], c[5], c[6]);
      const Vec3 lin = {v[J.iv], v[J.iv + 1], v[J.iv + 2]}, w = {v[J.iv + 3], v[J.iv + 4], v[J.iv + 5]};
      const Mat3 dR = exp3(w);
      const Vec3 dp = mul(exp6_v(w), lin);
      const Vec3 p = add(mul(R0, dp), Vec3{c[0], c[1], c[2]});
      std::array<double, 4> quat = quat_from_matrix(mul(R0, dR));
      const double d = quat[0] * c[3] + quat[1] * c[4] + quat[2] * c[5] + quat[3] * c[6];
      if (d < 0)
        for (double& x : quat) x = -x;
      const double n2 = quat[0] * quat[0] + quat[1] * quat[1] + quat[2] * quat[2] + quat[3] * quat[3];
      const double alpha = (3.0 - n2) / 2.0;
      for (int k = 0; k < 3; ++k) out[J.iq + k] = p[k];
      for (int k = 0; k < 4; ++k) out[J.iq + 3 + k] = alpha * quat[k];
    }
  }

  // Pinocchio's difference: log6(M0^-1 M1) on the free flyer, q1 - q0 on one-dof joints.
  void difference(const double* q0, const double* q1, double* v) const {
    for (size_t j = 1; j < model_.joints.size(); ++j) {
      const Joint& J = model_.joints[j];
      if (J.type != kFreeFlyer) {
        v[J.iv] = q1[J.iq] - q0[J.iq];
        continue;
      }
      const double *a = q0 + J.iq, *b = q1 + J.iq;
      const Mat3 R0 = matrix_from_quat(a[3], a[4], a[5], a[6]), R1 = matrix_from_quat(b[3], b[4], b[5], b[6]);
      const Mat3 dR = mul_at(R0, R1);
      const Vec3 dp = mul_t(R0, sub(Vec3{b[0], b[1], b[2]}, Vec3{a[0], a[1], a[2]}));
      const Vec3 w = log3(dR);
      const Vec3 lin = mul(exp6_v_inverse(w), dp);
      for (int k = 0; k < 3; ++k) {
        v[J.iv + k] = lin[k];
        v[J.iv + 3 + k] = w[k];
      }
    }
  }

  // held joints at their angles, free groups clamped to their limits, followers equal to their group
  void project(double* q) const {
    double* joints = q + 7;
    for (size_t i = 0; i < maps_.held.size(); ++i) joints[maps_.held[i]] = maps_.held_value[i];
    for (size_t k = 0; k < maps_.reps.size(); ++k) {
      double& x = joints[maps_.reps[k]];
      x = clip(x, maps_.lo[k], maps_.hi[k]);  // NaN kept, as numpy's
    }
    for (size_t i = 0; i < maps_.dependents.size(); ++i) joints[maps_.dependents[i]] = joints[maps_.dep_rep[i]];
  }

  // The 18 task errors at q (after a forward pass); Jacobians into A_ if asked.
  void task_errors(const double* q, const IKGoal& goal, bool jacobians, double* e) {
    forward(model_, data_, q);
    const SE3 Ml = frame_placement(model_, data_, maps_.fid_l), Mr = frame_placement(model_, data_, maps_.fid_r);
    const SE3 Mt = frame_placement(model_, data_, maps_.fid_t);
    const Vec3 ec = sub(goal.com, data_.com), el = sub(goal.p_left, Ml.p), er = sub(goal.p_right, Mr.p);
    const Vec3 rl = log3(mul_bt(goal.R_left, Ml.R)), rr = log3(mul_bt(goal.R_right, Mr.R));
    Vec3 rt;
    if (goal.torso_free_yaw) {
      const Vec3 z = Mt.R.col(2);
      const double sin_tilt = std::hypot(z[0], z[1]);
      const double k = sin_tilt > 1e-15 ? std::atan2(sin_tilt, z[2]) / sin_tilt : 1.0;
      rt = {k * z[1], -k * z[0], 0.0};
    } else {
      rt = log3(mul_bt(goal.R_torso, Mt.R));
    }
    const Vec3* blocks[6] = {&ec, &el, &rl, &er, &rr, &rt};
    for (int b = 0; b < 6; ++b)
      for (int r = 0; r < 3; ++r) e[3 * b + r] = (*blocks[b])[r];
    if (!jacobians) return;
    const int nv = model_.nv;
    com_jacobian(model_, data_, A_.data());
    frame_jacobian(model_, data_, maps_.fid_l, A_.data() + 3 * nv);
    frame_jacobian(model_, data_, maps_.fid_r, A_.data() + 9 * nv);
    frame_jacobian(model_, data_, maps_.fid_t, J6_.data());
    for (int i = 0; i < 3 * nv; ++i) A_[15 * nv + i] = J6_[3 * nv + i];
  }

  bool converged(const double* e) const {
    auto norm = [&](int b) { return std::sqrt(e[b] * e[b] + e[b + 1] * e[b + 1] + e[b + 2] * e[b + 2]); };
    return norm(0) < maps_.tol_p && norm(3) < maps_.tol_p && norm(9) < maps_.tol_p && norm(6) < maps_.tol_r &&
           norm(12) < maps_.tol_r && norm(15) < maps_.tol_r;
  }

  // One solve from the warm start q (or, with two history entries, from their constant-velocity extrapolation).
  IKOutcome solve(const std::vector<double>& q_start, const std::vector<std::vector<double>>& history,
                  const IKGoal& goal, int iterations, bool extrapolate) {
    const int nq = model_.nq, nv = model_.nv, n = n_red_;
    IKOutcome out;
    out.q = q_start;
    std::vector<double> v(nv), qn(nq);
    if (extrapolate && history.size() == 2) {
      difference(history[0].data(), history[1].data(), v.data());
      integrate(history[1].data(), v.data(), out.q.data());
      project(out.q.data());
    }
    const std::vector<double>& scale_rows = goal.torso_free_yaw ? maps_.row_scale_yaw_free : maps_.row_scale;
    std::vector<double> H(n * n), g(n), u(n), lb(n), ub(n), b(18);
    while (true) {
      const bool last = out.taken >= iterations;
      task_errors(out.q.data(), goal, !last, out.e);
      out.converged = converged(out.e);
      if (last || out.converged) break;
      // reduced, weighted task rows: Ar = diag(scale) A M
      for (int r = 0; r < 18; ++r) {
        const double s = scale_rows[r];
        for (int c = 0; c < n; ++c) Ar_[r * n + c] = A_[r * nv + maps_.cols[c]];
        for (const auto& [red, col] : maps_.dep_pairs) Ar_[r * n + red] += A_[r * nv + col];
        for (int c = 0; c < n; ++c) Ar_[r * n + c] *= s;
        b[r] = out.e[r] * s;
      }
      double cost = 0.0;
      for (int r = 0; r < 18; ++r) cost += b[r] * b[r];
      for (int i = 0; i < n; ++i) {
        for (int j = i; j < n; ++j) {
          double h = 0.0;
          for (int r = 0; r < 18; ++r) h += Ar_[r * n + i] * Ar_[r * n + j];
          H[i * n + j] = H[j * n + i] = h;
        }
        double gi = 0.0;
        for (int r = 0; r < 18; ++r) gi += Ar_[r * n + i] * b[r];
        g[i] = gi;
      }
      const double wp = maps_.weight_posture;
      for (size_t k = 0; k < maps_.posture_red.size(); ++k) {
        const int red = maps_.posture_red[k];
        const double ep = maps_.posture_target[k] - out.q[maps_.posture_q[k]];
        H[red * n + red] += wp;
        g[red] += wp * ep;
        cost += wp * ep * ep;
      }
      const double damp = maps_.damping + maps_.lm_damping * cost;
      for (int i = 0; i < n; ++i) H[i * n + i] += damp;
      for (int i = 0; i < 6; ++i) {
        lb[i] = -1e30;
        ub[i] = 1e30;
      }
      const double s = maps_.max_joint_step;
      for (int k = 0; k < n - 6; ++k) {
        const double qj = out.q[7 + maps_.reps[k]];
        lb[6 + k] = std::max(maps_.lo[k] - qj, -s);  // np.maximum / np.minimum: no NaN reaches here (H, g first)
        ub[6 + k] = std::min(maps_.hi[k] - qj, s);
      }
      const bool active = box_qp(H, g, lb, ub, u, n);
      out.constrained += active;
      for (int i = 0; i < nv; ++i) {
        const int from = maps_.expand_from[i];
        v[i] = from < n ? u[from] : 0.0;
      }
      integrate(out.q.data(), v.data(), qn.data());
      project(qn.data());
      out.q.swap(qn);
      out.taken += 1;
    }
    return out;
  }

 private:
  // V(w) of exp6: the translation of exp6(v, w) is V(w) v
  static Mat3 exp6_v(const Vec3& w) {
    const double t2 = dot(w, w), t = std::sqrt(t2);
    double b, c;  // (1 - cos t) / t^2, (t - sin t) / t^3
    if (t < 1e-4) {
      b = 0.5 - t2 / 24.0;
      c = 1.0 / 6.0 - t2 / 120.0;
    } else {
      b = (1.0 - std::cos(t)) / t2;
      c = (t - std::sin(t)) / (t2 * t);
    }
    return skew_poly(w, 1.0, b, c);
  }
  // V(w)^-1 = I - [w]/2 + (1/t^2) (1 - t sin t / (2 (1 - cos t))) [w]^2
  static Mat3 exp6_v_inverse(const Vec3& w) {
    const double t2 = dot(w, w), t = std::sqrt(t2);
    double c;
    if (t < 1e-4) {
      c = 1.0 / 12.0 + t2 / 720.0;
    } else {
      c = (1.0 - t * std::sin(t) / (2.0 * (1.0 - std::cos(t)))) / t2;
    }
    return skew_poly(w, 1.0, -0.5, c);
  }
  // a I + b [w] + c [w]^2
  static Mat3 skew_poly(const Vec3& w, double a, double b, double c) {
    const double x = w[0], y = w[1], z = w[2];
    const Mat3 K = {{{0, -z, y}, {z, 0, -x}, {-y, x, 0}}};
    const Mat3 K2 = mul(K, K);
    Mat3 M;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) M.m[i][j] = (i == j ? a : 0.0) + b * K.m[i][j] + c * K2.m[i][j];
    return M;
  }

  Model model_;
  IKMaps maps_;
  Data data_;
  int n_red_;
  std::vector<double> A_, J6_, Ar_;
};

}  // namespace walker
