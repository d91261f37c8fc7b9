// The numerics of one state-estimator tick (walker/estimation): the IMU's complementary orientation filter
// (orientation.py), the FSR force clip and sums, the support tracker (support.py), the floating-base
// reconstruction from encoders, IMU and support sole (base.py), the anchors and leg odometry of
// StateEstimator.update (estimator.py), the clipped ZMP measurement (zmp.py) and the CoM velocity filter
// (velocity.py). Each step is the Python one's arithmetic in the Python one's order; where the Python code calls
// numpy's BLAS (3 x 3 products, matrix-vector products, a 4-vector's dot product) the sums here run in the
// written order, so the two agree to a few units in the last place, not bit for bit. The Python class builds the
// frame layout and the settings and reads the results; this file knows no robot and no record format.
//
// A tick is a transaction: StateEstimator::begin works on a copy of the state and StateEstimator::finish
// commits it only when the whole tick succeeded, so a record the estimator refuses leaves it as it was.
#pragma once

#include <array>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "kinematics.hpp"

namespace walker {

using Quat = std::array<double, 4>;  // (w, x, y, z)

enum Side { kLeft = 0, kRight = 1, kNoSide = -1 };

// A record the estimator cannot use. `code` names the check that failed ("joints", "imu", "imu_shape",
// "quaternion", "anchor", "fsr", "time"); `values` carry the numbers the Python error message needs. The Python
// wrapper turns it into the error the Python estimator raises for the same record.
struct EstimatorInputError : std::runtime_error {
  std::string code;
  std::vector<double> values;
  explicit EstimatorInputError(const std::string& c, std::vector<double> v = {})
      : std::runtime_error("estimator input rejected: " + c), code(c), values(std::move(v)) {}
};

// A read-only view of a record's array: its values (C order) and whether it is one-dimensional.
struct Values {
  const double* data = nullptr;
  long size = 0;
  bool flat = true;
  bool is(long n) const { return flat && size == n; }
};

// ------------------------------------------------------------------------------------------------ quaternions

// Hamilton product of (w, x, y, z) quaternions (walker.model.joint_map.quat_product).
inline Quat quat_product(const Quat& a, const Quat& b) {
  return {a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3], a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2],
          a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1], a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0]};
}

// The unit quaternion of the rotation vector (x, y, z) (orientation._exp).
inline Quat quat_exp(double x, double y, double z) {
  const double angle = std::sqrt(x * x + y * y + z * z);
  if (angle == 0.0) return {1.0, 0.0, 0.0, 0.0};
  const double s = std::sin(angle / 2) / angle;
  return {std::cos(angle / 2), s * x, s * y, s * z};
}

// The rotation vector of a unit quaternion, the shorter way round (orientation._log).
inline Vec3 quat_log(Quat q) {
  if (q[0] < 0.0) q = {-q[0], -q[1], -q[2], -q[3]};
  const double s = std::sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (s == 0.0) return {0.0, 0.0, 0.0};
  const double k = 2.0 * std::atan2(s, q[0]) / s;
  return {k * q[1], k * q[2], k * q[3]};
}

// Rotation matrix of a (w, x, y, z) quaternion, normalised first (base.quat_wxyz_to_matrix); a quaternion that
// cannot be normalised (zero, NaN) is refused with its values.
inline Mat3 quat_rotation(const Quat& q) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  const double n2 = w * w + x * x + y * y + z * z;
  if (!(n2 > 1e-18)) throw EstimatorInputError("quaternion", {w, x, y, z});
  const double n = std::sqrt(n2);
  w /= n, x /= n, y /= n, z /= n;
  return matrix_from_quat(x, y, z, w);  // its products are this order's (a product commutes exactly)
}

// ------------------------------------------------------------------------------------------- orientation filter

// The state of orientation.OrientationFilter: no estimate yet (`started` false), or the estimate `q` at time `t`
// with the rate `rate` of that record and the count `n` of records since the (re)start.
struct OrientationState {
  bool started = false;
  Quat q = {1.0, 0.0, 0.0, 0.0};
  double t = 0.0;
  Vec3 rate = {0.0, 0.0, 0.0};
  long n = 0;
};

// One update of the complementary filter of time constant tau > 0 (OrientationFilter.update; tau = 0 passes the
// record through and is the caller's business). A record no later than the last restarts the filter, one at the
// same time returns the estimate unchanged; a non-finite or zero orientation, or a non-finite rate, is refused.
inline Quat orientation_update(OrientationState& s, double tau, double t, const Values& quat, const Values& gyro) {
  if (!quat.is(4) || !gyro.is(3)) throw EstimatorInputError("imu_shape");
  const double qw = quat.data[0], qx = quat.data[1], qy = quat.data[2], qz = quat.data[3];
  const double gx = gyro.data[0], gy = gyro.data[1], gz = gyro.data[2];
  const double norm = std::sqrt(qw * qw + qx * qx + qy * qy + qz * qz);
  if (!(std::isfinite(norm) && norm > 0.0 && std::isfinite(gx) && std::isfinite(gy) && std::isfinite(gz)))
    throw EstimatorInputError("imu");
  const Quat measured = {qw / norm, qx / norm, qy / norm, qz / norm};
  if (s.started && t == s.t) return s.q;
  if (!s.started || t < s.t) {
    s.started = true;
    s.q = measured;
    s.t = t;
    s.rate = {gx, gy, gz};
    s.n = 1;
    return measured;
  }
  const double dt = t - s.t;
  s.n += 1;
  const double half = 0.5 * dt;
  const Quat q = quat_product(s.q, quat_exp(half * (s.rate[0] + gx), half * (s.rate[1] + gy), half * (s.rate[2] + gz)));
  const double a = dt / (tau + dt), b = 1.0 / static_cast<double>(s.n);
  const double alpha = b > a ? b : a;  // Python's max(a, b): the first unless the second is larger (NaN kept)
  const Vec3 e = quat_log(quat_product({q[0], -q[1], -q[2], -q[3]}, measured));
  const Quat r = quat_product(q, quat_exp(alpha * e[0], alpha * e[1], alpha * e[2]));
  const double n = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2] + r[3] * r[3]);
  s.q = {r[0] / n, r[1] / n, r[2] / n, r[3] / n};
  s.t = t;
  s.rate = {gx, gy, gz};
  return s.q;
}

// Stand-alone filter (tests hold it to OrientationFilter record by record).
class OrientationFilter {
 public:
  explicit OrientationFilter(double tau) : tau_(tau) {
    if (!(tau >= 0.0 && tau <= 10.0)) throw std::invalid_argument("time constant must be in [0, 10] s");
  }
  // The filtered orientation; with tau = 0 the reported one as it is.
  Quat update(double t, const Values& quat, const Values& gyro) {
    if (tau_ == 0.0) {
      if (!quat.is(4)) throw EstimatorInputError("imu_shape");
      return {quat.data[0], quat.data[1], quat.data[2], quat.data[3]};
    }
    return orientation_update(state_, tau_, t, quat, gyro);
  }
  const OrientationState& state() const { return state_; }
  double tau() const { return tau_; }

 private:
  double tau_;
  OrientationState state_;
};

// --------------------------------------------------------------------------------------- floating base

// Points rigid on one sole (FSRs): their rows in the point list and their offsets in that sole's frame.
struct SolePoints {
  int side = kLeft;
  std::vector<int> rows;
  std::vector<Vec3> offsets;
};

// Which frames the reconstruction reads (FloatingBaseEstimator's layout, after any set_sole_points).
struct BaseLayout {
  int imu = 0;
  std::array<int, 2> soles = {0, 0};  // frame ids of the left and right sole
  int n_points = 0;
  std::vector<SolePoints> rigid;      // later groups overwrite earlier ones where rows repeat
  std::vector<int> loose_rows, loose_frames;  // every other point: its row and its frame
};

// A reconstructed base and what follows from it, world frame (FloatingBaseEstimator.update's results).
struct BaseReconstruction {
  Mat3 R;                     // R_world_base
  Vec3 p = {0, 0, 0};         // p_world_base
  Vec3 com = {0, 0, 0};
  std::array<SE3, 2> soles;   // world placements of the left and right sole
  std::vector<Vec3> points;   // n_points world positions
};

// The floating-base reconstruction (base.py's module docstring): one forward pass with the base at the origin
// (set_joints) gives every frame relative to the base; the IMU orientation and a support sole's world position
// then place the base, and everything else follows by one rigid motion.
class FloatingBase {
 public:
  FloatingBase(Model model, BaseLayout layout)
      : model_(std::move(model)), layout_(std::move(layout)), data_(model_), q_(model_.nq, 0.0) {
    model_.finish();
    if (model_.joints.size() < 2 || model_.joints[1].type != kFreeFlyer || model_.joints[1].iq != 0)
      throw std::invalid_argument("the model's first joint must be a free flyer at q[0:7]");
    const int nf = static_cast<int>(model_.frames.size());
    auto frame_ok = [nf](int f) { return f >= 0 && f < nf; };
    if (!frame_ok(layout_.imu) || !frame_ok(layout_.soles[0]) || !frame_ok(layout_.soles[1]))
      throw std::invalid_argument("IMU or sole frame id out of range");
    std::vector<char> covered(layout_.n_points, 0);
    auto row_ok = [&](int r) { return r >= 0 && r < layout_.n_points; };
    for (const SolePoints& g : layout_.rigid) {
      if (g.side != kLeft && g.side != kRight) throw std::invalid_argument("rigid points: side must be 0 or 1");
      if (g.rows.size() != g.offsets.size()) throw std::invalid_argument("rigid points: one offset per row");
      for (int r : g.rows) {
        if (!row_ok(r)) throw std::invalid_argument("rigid points: row out of range");
        covered[r] = 1;
      }
    }
    if (layout_.loose_rows.size() != layout_.loose_frames.size())
      throw std::invalid_argument("loose points: one frame per row");
    for (size_t i = 0; i < layout_.loose_rows.size(); ++i) {
      if (!row_ok(layout_.loose_rows[i]) || !frame_ok(layout_.loose_frames[i]))
        throw std::invalid_argument("loose points: row or frame out of range");
      covered[layout_.loose_rows[i]] = 1;
    }
    for (char c : covered)
      if (!c) throw std::invalid_argument("every point needs a sole offset or a frame");
    q_[6] = 1.0;  // identity base orientation (x, y, z, w)
    base_loose_.assign(layout_.loose_rows.size(), Vec3{0, 0, 0});
  }

  const Model& model() const { return model_; }
  int n_joints() const { return model_.nq - 7; }
  int n_points() const { return layout_.n_points; }

  // The forward pass at joint angles `joints` (robot order, n_joints of them) with the base at the origin.
  void set_joints(const double* joints) {
    std::copy(joints, joints + n_joints(), q_.begin() + 7);
    forward(model_, data_, q_.data());
    R_base_imu_ = frame_placement(model_, data_, layout_.imu).R;
    for (int s = 0; s < 2; ++s) base_soles_[s] = frame_placement(model_, data_, layout_.soles[s]);
    for (size_t i = 0; i < layout_.loose_frames.size(); ++i)
      base_loose_[i] = frame_placement(model_, data_, layout_.loose_frames[i]).p;
  }

  // The base with sole `support` at `p_world_sole` and orientation R_world_base = R_world_imu base_R_imu^T, at
  // the joints of the last set_joints.
  BaseReconstruction reconstruct(const Mat3& R_world_imu, int support, const Vec3& p_world_sole) const {
    BaseReconstruction b;
    b.R = mul_bt(R_world_imu, R_base_imu_);
    b.p = sub(p_world_sole, mul(b.R, base_soles_[support].p));
    b.com = add(b.p, mul(b.R, data_.com));
    const SE3 M_world_base{b.R, b.p};
    for (int s = 0; s < 2; ++s) b.soles[s] = compose(M_world_base, base_soles_[s]);
    b.points.assign(layout_.n_points, Vec3{0, 0, 0});
    for (const SolePoints& g : layout_.rigid) {
      const SE3& M = b.soles[g.side];
      for (size_t i = 0; i < g.rows.size(); ++i) b.points[g.rows[i]] = add(M.p, mul(M.R, g.offsets[i]));
    }
    for (size_t i = 0; i < layout_.loose_rows.size(); ++i)
      b.points[layout_.loose_rows[i]] = add(b.p, mul(b.R, base_loose_[i]));
    return b;
  }

 private:
  Model model_;
  BaseLayout layout_;
  Data data_;
  std::vector<double> q_;
  Mat3 R_base_imu_ = Mat3::identity();
  std::array<SE3, 2> base_soles_;
  std::vector<Vec3> base_loose_;
};

// ------------------------------------------------------------------------------------------- state estimator

// EstimatorConfig's numbers (and FilteredDifference's tau = 1 / (2 pi f_c), as the Python object computed it).
struct EstimatorSettings {
  double min_contact_force = 1.0;
  double hysteresis = 0.1;
  double velocity_tau = 0.0;
  double ground_height = 0.0;
  double odometry_min_share = 0.25;
  double orientation_tau = 0.1;
  int fsr_per_foot = 4;  // the first fsr_per_foot points are the left foot's FSRs, the next ones the right's
};

// Everything StateEstimator.update carries from one tick to the next.
struct EstimatorState {
  OrientationState orientation;
  int support = kNoSide;  // SupportTracker.support
  // FilteredDifference: no sample yet, or the last sample x at time t and the velocity
  bool velocity_started = false;
  double velocity_t = 0.0;
  Vec3 velocity_x = {0, 0, 0}, velocity = {0, 0, 0};
  std::array<Vec3, 2> anchors = {Vec3{0, 0, 0}, Vec3{0, 0, 0}};   // the soles' world positions while supporting
  std::array<Vec3, 2> odometry = {Vec3{0, 0, 0}, Vec3{0, 0, 0}};  // the same by leg odometry
  Vec3 offset_sum = {0, 0, 0};  // the other sole's offsets from the support sole over this double support
  long offset_n = 0;
};

// One tick's results (Estimate's fields).
struct EstimateResult {
  int support = kLeft;
  bool changed = false;
  BaseReconstruction base;
  std::vector<double> joints;  // robot order
  Vec3 com_velocity = {0, 0, 0}, com_odometry = {0, 0, 0};
  std::array<double, 2> force = {0, 0};  // each foot's clipped FSR sum
  std::array<bool, 2> has_cop = {false, false};
  std::array<Vec3, 2> cop = {Vec3{0, 0, 0}, Vec3{0, 0, 0}};
  bool has_zmp = false;
  std::array<double, 2> zmp = {0, 0};
};

class StateEstimator {
 public:
  StateEstimator(FloatingBase base, EstimatorSettings settings)
      : base_(std::move(base)), cfg_(settings), joints_(base_.n_joints(), 0.0) {
    if (base_.n_points() != 2 * cfg_.fsr_per_foot) throw std::invalid_argument("need fsr_per_foot points per foot");
  }

  const FloatingBase& base() const { return base_; }
  const EstimatorState& state() const { return state_; }
  // Replace the state (a copy's, say) or one anchor; a tick in progress is dropped (begin again).
  void set_state(const EstimatorState& s) {
    state_ = s;
    pending_ = false;
  }
  void set_anchor(int side, const Vec3& p) {
    state_.anchors.at(side) = p;
    pending_ = false;
  }

  // The record's joint order: robot joint i is record entry take[i] of n_record.
  void set_joint_order(std::vector<int> take, long n_record) {
    if (static_cast<int>(take.size()) != base_.n_joints()) throw std::invalid_argument("take needs one entry per joint");
    for (int k : take)
      if (k < 0 || k >= n_record) throw std::invalid_argument("take entry out of range");
    take_ = std::move(take);
    n_record_ = n_record;
    has_order_ = true;
  }

  // First half of a tick (StateEstimator.update up to the support foot): joints, orientation, clipped forces and
  // the support tracker, on a copy of the state. Returns the support foot (the caller may need it to choose the
  // support sole's position).
  int begin(double t, const Values& q, const Values& quat, const Values& gyro, const Values& fsr_left,
            const Values& fsr_right) {
    pending_ = false;
    if (!has_order_) throw std::logic_error("set_joint_order first");
    if (!q.is(n_record_)) throw EstimatorInputError("joints");
    next_ = state_;
    t_ = t;
    for (size_t i = 0; i < take_.size(); ++i) joints_[i] = q.data[take_[i]];
    if (cfg_.orientation_tau == 0.0) {
      quat_ok_ = quat.is(4);  // checked where the Python estimator checks it: at the reconstruction
      if (quat_ok_) quat_ = {quat.data[0], quat.data[1], quat.data[2], quat.data[3]};
    } else {
      quat_ = orientation_update(next_.orientation, cfg_.orientation_tau, t, quat, gyro);
      quat_ok_ = true;
    }
    // np.maximum(f, 0.0): NaN stays, everything not above zero (-0.0 too) becomes 0.0; sums in index order
    fsr_ok_ = fsr_left.is(cfg_.fsr_per_foot) && fsr_right.is(cfg_.fsr_per_foot);
    const Values* feet[2] = {&fsr_left, &fsr_right};
    for (int s = 0; s < 2; ++s) {
      std::vector<double>& f = forces_[s];
      f.resize(feet[s]->size);
      double sum = 0.0;
      for (long j = 0; j < feet[s]->size; ++j) {
        const double v = feet[s]->data[j];
        f[j] = std::isnan(v) ? v : (v > 0.0 ? v : 0.0);
        sum = j == 0 ? f[j] : sum + f[j];
      }
      force_[s] = sum;
    }
    previous_ = next_.support;
    changed_ = track(next_.support, force_[0], force_[1]);
    pending_ = true;
    return next_.support;
  }

  // Second half: the support sole's position (`p_support`, nullptr for the anchor; `p_shape_ok` false for one
  // that is not (x, y, z)), the reconstruction, odometry, ZMP and CoM velocity; then the state is committed.
  EstimateResult finish(const double* p_support, bool p_shape_ok) {
    if (!pending_) throw std::logic_error("finish without begin");
    pending_ = false;
    EstimatorState& s = next_;
    const int support = s.support;
    EstimateResult out;
    out.support = support;
    out.changed = changed_;
    // the checks in the Python estimator's order: a given support position before the orientation
    bool hold = changed_;
    if (p_support != nullptr) {
      Vec3& anchor = s.anchors[support];
      if (!p_shape_ok) throw EstimatorInputError("anchor", {static_cast<double>(support)});
      // a stance foot's anchor stays the same for many ticks: bit for bit the same, it is kept as it is
      if (std::memcmp(p_support, anchor.data(), sizeof(Vec3)) != 0) {
        hold = hold || p_support[0] != anchor[0] || p_support[1] != anchor[1] || p_support[2] != anchor[2];
        if (!(std::isfinite(p_support[0]) && std::isfinite(p_support[1]) && std::isfinite(p_support[2])))
          throw EstimatorInputError("anchor", {static_cast<double>(support)});
        anchor = {p_support[0], p_support[1], p_support[2]};
      }
    }
    if (!quat_ok_) throw EstimatorInputError("quaternion");
    const Mat3 R_world_imu = quat_rotation(quat_);
    base_.set_joints(joints_.data());
    if (changed_ && p_support == nullptr && previous_ != kNoSide) {
      // continuity across the switch: the new support sole where the old reference puts it now
      Vec3 p_new = base_.reconstruct(R_world_imu, previous_, s.anchors[previous_]).soles[support].p;
      p_new[2] = cfg_.ground_height;
      s.anchors[support] = p_new;
    }
    out.base = base_.reconstruct(R_world_imu, support, s.anchors[support]);
    if (previous_ != kNoSide) odometry(s, out.base, support, previous_, changed_);
    for (int k = 0; k < 3; ++k) out.com_odometry[k] = out.base.com[k] + (s.odometry[support][k] - s.anchors[support][k]);
    if (!fsr_ok_) throw EstimatorInputError("fsr");
    zmp(out);
    out.com_velocity = velocity(s, t_, out.base.com, hold);
    out.joints = joints_;
    state_ = next_;  // the tick succeeded: commit
    return out;
  }

 private:
  // SupportTracker.update: switch on the load share with hysteresis, hold it without load. Returns whether the
  // support changed.
  bool track(int& support, double force_left, double force_right) const {
    const double total = force_left + force_right;
    const int previous = support;
    if (total < cfg_.min_contact_force || total <= 0.0) {
      if (support == kNoSide) support = kLeft;
      return false;
    }
    const double share = force_left / total;
    if (support == kNoSide) {
      support = share >= 0.5 ? kLeft : kRight;
      return false;
    }
    if (support == kRight && share > 0.5 + cfg_.hysteresis)
      support = kLeft;
    else if (support == kLeft && share < 0.5 - cfg_.hysteresis)
      support = kRight;
    return support != previous;
  }

  // StateEstimator._odometry: average the other sole's offset from `previous` over the planted double support,
  // chain it at a switch.
  void odometry(EstimatorState& s, const BaseReconstruction& b, int support, int previous, bool changed) const {
    const int other = 1 - previous;
    const double fl = force_[0], fr = force_[1];
    const double weaker = fr < fl ? fr : fl;  // Python's min(fl, fr)
    const bool planted = weaker >= cfg_.min_contact_force && weaker >= cfg_.odometry_min_share * (fl + fr);
    if (!planted) {
      s.offset_n = 0;
      if (!changed) return;
    }
    const Vec3 o = sub(b.soles[other].p, b.soles[previous].p);
    s.offset_sum = s.offset_n == 0 ? o : add(s.offset_sum, o);
    s.offset_n += 1;
    if (changed) {
      const double n = static_cast<double>(s.offset_n);
      Vec3 p_new;
      for (int k = 0; k < 3; ++k) p_new[k] = s.odometry[previous][k] + s.offset_sum[k] / n;
      p_new[2] = cfg_.ground_height;
      s.odometry[support] = p_new;
      s.offset_n = 0;
    }
  }

  // measure_zmp_clipped on the FSR points of the reconstruction.
  void zmp(EstimateResult& out) const {
    const int n = cfg_.fsr_per_foot;
    std::array<Vec3, 2> moment;
    for (int s = 0; s < 2; ++s) {
      Vec3 m = {0, 0, 0};
      for (int j = 0; j < n; ++j) {
        const Vec3& p = out.base.points[s * n + j];
        const double f = forces_[s][j];
        for (int k = 0; k < 3; ++k) m[k] = j == 0 ? f * p[k] : m[k] + f * p[k];
      }
      moment[s] = m;
      const double F = force_[s];
      out.force[s] = F;
      out.has_cop[s] = F >= cfg_.min_contact_force && F > 0.0;
      if (out.has_cop[s]) out.cop[s] = {m[0] / F, m[1] / F, m[2] / F};
    }
    const double F = force_[0] + force_[1];
    out.has_zmp = F >= cfg_.min_contact_force && F > 0.0;
    if (out.has_zmp) out.zmp = {(moment[0][0] + moment[1][0]) / F, (moment[0][1] + moment[1][1]) / F};
  }

  // FilteredDifference.update of the CoM.
  Vec3 velocity(EstimatorState& s, double t, const Vec3& x, bool hold) const {
    if (!s.velocity_started) {
      s.velocity_started = true;
      s.velocity_t = t;
      s.velocity_x = x;
      s.velocity = {0, 0, 0};
      return s.velocity;
    }
    const double dt = t - s.velocity_t;
    if (dt == 0.0 && x[0] == s.velocity_x[0] && x[1] == s.velocity_x[1] && x[2] == s.velocity_x[2])
      return s.velocity;  // the same record again: nothing new
    if (!(dt > 0.0)) throw EstimatorInputError("time", {s.velocity_t});
    if (!hold) {
      const double a = dt / (dt + cfg_.velocity_tau);
      const Vec3 v = s.velocity, p = s.velocity_x;
      for (int k = 0; k < 3; ++k) s.velocity[k] = v[k] + a * ((x[k] - p[k]) / dt - v[k]);
    }
    s.velocity_t = t;
    s.velocity_x = x;
    return s.velocity;
  }

  FloatingBase base_;
  EstimatorSettings cfg_;
  EstimatorState state_, next_;  // committed; the tick in progress
  std::vector<int> take_;
  long n_record_ = 0;
  bool has_order_ = false;
  // the tick in progress (begin -> finish)
  bool pending_ = false;
  double t_ = 0.0;
  std::vector<double> joints_;
  Quat quat_ = {1, 0, 0, 0};
  bool quat_ok_ = false, fsr_ok_ = false, changed_ = false;
  int previous_ = kNoSide;
  std::array<std::vector<double>, 2> forces_;
  std::array<double, 2> force_ = {0, 0};
};

}  // namespace walker
