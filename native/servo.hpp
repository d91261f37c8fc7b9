// The servo targets of a control tick from the IK's joint targets (walker/control/servo_targets.py):
//
//     q = q_ik + lag_gain * (q_ik - q_ik_previous) / dt + share * offsets(tau),   tau = g(q) - sum J^T f
//
// the velocity feedforward of the servos' lag, then the servo-compliance feedforward tau / kp of the torques
// that hold the IK's configuration against gravity and the LIPM's ground force (walker/control/compliance.py).
// Every entry by the operations of the numpy code, in its order, so the two give the same numbers.
#pragma once

#include <stdexcept>
#include <utility>
#include <vector>

#include "ik.hpp"
#include "kinematics.hpp"

namespace walker::servo {

// Generalised forces (nv) holding the IK kernel's configuration (its last kinematics) against gravity
// (gravity_vector) and the LIPM's ground force m (omega^2 (c - p), g), omega^2 = gravity / com_height, acting at
// the ZMP p = (px, py) on the loaded soles (ground_loads; support 0 double, 1 left, 2 right; c = (cx, cy)).
inline void lipm_static_forces(const NativeIK& ik, const Vec3& gravity_vector, int fid_l, int fid_r, int support,
                               double px, double py, double cx, double cy, double gravity, double com_height,
                               double mass, double* tau) {
  const Model& model = ik.model();
  const double w2 = gravity / com_height;
  const Vec3 force = {mass * (w2 * (cx - px)), mass * (w2 * (cy - py)), mass * gravity};
  const Frame &Fl = model.frames.at(fid_l), &Fr = model.frames.at(fid_r);
  const Vec3 o_l = frame_placement(model, ik.data(), fid_l).p;
  const Vec3 o_r = frame_placement(model, ik.data(), fid_r).p;
  std::vector<PointForce> loads;
  ground_loads(o_l, o_r, Fl.parent, Fr.parent, support, px, py, force, loads);
  static_forces(model, ik.data(), gravity_vector, loads, tau);
}

// The constants of the servo targets; compute() per tick.
struct Targets {
  std::vector<double> lag_gain;  // [s] per joint; empty: no velocity feedforward
  double dt = 0.0;               // [s] control period
  std::vector<double> inv_kp;    // [rad/(N m)] per joint, 0 for a joint without its own motor
  std::vector<std::pair<int, int>> pairs;  // (driver, follower) joints of one motor
  double share = 1.0;            // of the compliance feedforward
  Vec3 gravity_vector{};         // the model's, for g(q)
  int fid_l = 0, fid_r = 0;      // sole frames
  double gravity = 0.0, com_height = 0.0, mass = 0.0;

  int joints() const { return static_cast<int>(inv_kp.size()); }

  // q (joints()) from the IK's joint targets q_ik (joints()) and the last tick's (previous; nullptr: none yet,
  // no velocity term), on the IK kernel's kinematics of its solution.
  void compute(const NativeIK& ik, const double* q_ik, const double* previous, int support, double px, double py,
               double cx, double cy, double* q) const {
    const int n = joints();
    if (ik.model().nv != n + 6) throw std::invalid_argument("the IK's model does not have the servo targets' joints");
    for (int i = 0; i < n; ++i) q[i] = q_ik[i];
    if (previous != nullptr && !lag_gain.empty())
      for (int i = 0; i < n; ++i) q[i] = q[i] + lag_gain[i] * ((q_ik[i] - previous[i]) / dt);
    std::vector<double> tau(n + 6);
    lipm_static_forces(ik, gravity_vector, fid_l, fid_r, support, px, py, cx, cy, gravity, com_height, mass,
                       tau.data());
    double* t = tau.data() + 6;  // the joint rows
    for (const auto& [a, b] : pairs) {  // a coupled pair's torques both go to the driver's target
      t[a] += t[b];
      t[b] = 0.0;
    }
    std::vector<double> out(n);
    for (int i = 0; i < n; ++i) out[i] = t[i] * inv_kp[i];
    for (const auto& [a, b] : pairs) out[b] = out[a];
    for (int i = 0; i < n; ++i) q[i] = q[i] + share * out[i];
  }
};

}  // namespace walker::servo
