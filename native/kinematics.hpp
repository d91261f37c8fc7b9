// Tree kinematics of a free-flyer + revolute-joint robot, exported from a Pinocchio model
// (walker/kinematics/native.py): joint and frame placements, CoM, world-aligned Jacobians and static
// generalised forces. Conventions are Pinocchio's: oMi[j] = oMi[parent] * placement[j] * M_j(q); a free-flyer's
// velocity is (linear, angular) in its own frame; frame Jacobians are LOCAL_WORLD_ALIGNED (the frame origin's
// velocity and the angular velocity, both in world axes).
#pragma once

#include <array>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace walker {

using Vec3 = std::array<double, 3>;

struct Mat3 {
  double m[3][3];
  static Mat3 identity() { return Mat3{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}}; }
  Vec3 col(int k) const { return {m[0][k], m[1][k], m[2][k]}; }
};

// min(max(x, lo), hi) as numpy's clip and Python's min / max: a NaN stays NaN (std::fmin / fmax would drop it,
// and a NaN input must reach the servo targets, where the closed loop reports the run as diverged).
inline double clip(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

inline Vec3 add(const Vec3& a, const Vec3& b) { return {a[0] + b[0], a[1] + b[1], a[2] + b[2]}; }
inline Vec3 sub(const Vec3& a, const Vec3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
inline Vec3 scale(double s, const Vec3& a) { return {s * a[0], s * a[1], s * a[2]}; }
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline Vec3 mul(const Mat3& R, const Vec3& v) {
  return {R.m[0][0] * v[0] + R.m[0][1] * v[1] + R.m[0][2] * v[2], R.m[1][0] * v[0] + R.m[1][1] * v[1] + R.m[1][2] * v[2],
          R.m[2][0] * v[0] + R.m[2][1] * v[1] + R.m[2][2] * v[2]};
}
inline Vec3 mul_t(const Mat3& R, const Vec3& v) {  // R^T v
  return {R.m[0][0] * v[0] + R.m[1][0] * v[1] + R.m[2][0] * v[2], R.m[0][1] * v[0] + R.m[1][1] * v[1] + R.m[2][1] * v[2],
          R.m[0][2] * v[0] + R.m[1][2] * v[1] + R.m[2][2] * v[2]};
}
inline Mat3 mul(const Mat3& A, const Mat3& B) {
  Mat3 C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C.m[i][j] = A.m[i][0] * B.m[0][j] + A.m[i][1] * B.m[1][j] + A.m[i][2] * B.m[2][j];
  return C;
}
inline Mat3 mul_bt(const Mat3& A, const Mat3& B) {  // A B^T
  Mat3 C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C.m[i][j] = A.m[i][0] * B.m[j][0] + A.m[i][1] * B.m[j][1] + A.m[i][2] * B.m[j][2];
  return C;
}
inline Mat3 mul_at(const Mat3& A, const Mat3& B) {  // A^T B
  Mat3 C;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) C.m[i][j] = A.m[0][i] * B.m[0][j] + A.m[1][i] * B.m[1][j] + A.m[2][i] * B.m[2][j];
  return C;
}

struct SE3 {
  Mat3 R = Mat3::identity();
  Vec3 p = {0, 0, 0};
};
inline SE3 compose(const SE3& a, const SE3& b) { return SE3{mul(a.R, b.R), add(mul(a.R, b.p), a.p)}; }

// Rotation of angle |w| about w (Rodrigues), exact at small angles through the series of its coefficients.
inline Mat3 exp3(const Vec3& w) {
  const double t2 = dot(w, w), t = std::sqrt(t2);
  double a, b;  // sin t / t, (1 - cos t) / t^2
  if (t < 1e-4) {
    a = 1.0 - t2 / 6.0;
    b = 0.5 - t2 / 24.0;
  } else {
    a = std::sin(t) / t;
    b = (1.0 - std::cos(t)) / t2;
  }
  const double x = w[0], y = w[1], z = w[2];
  Mat3 R;
  R.m[0][0] = 1.0 - b * (y * y + z * z);
  R.m[1][1] = 1.0 - b * (x * x + z * z);
  R.m[2][2] = 1.0 - b * (x * x + y * y);
  R.m[0][1] = b * x * y - a * z;
  R.m[1][0] = b * x * y + a * z;
  R.m[0][2] = b * x * z + a * y;
  R.m[2][0] = b * x * z - a * y;
  R.m[1][2] = b * y * z - a * x;
  R.m[2][1] = b * y * z + a * x;
  return R;
}

// The rotation vector of R (Pinocchio's log3): theta / (2 sin theta) * vee(R - R^T), with its series at small
// angles. Beyond a quarter turn, where vee shrinks towards a half turn and acos loses digits (3e-9 rad at 1e-7
// from it), the angle comes from atan2(|vee| / 2, cos theta) and the axis from the symmetric part,
// R_ij + R_ji = 2 (1 - cos theta) n_i n_j, taken off its largest diagonal entry; its sign from the skew part.
inline Vec3 log3(const Mat3& R) {
  const double tr = R.m[0][0] + R.m[1][1] + R.m[2][2];
  const double c = clip(0.5 * (tr - 1.0), -1.0, 1.0);
  const Vec3 v = {R.m[2][1] - R.m[1][2], R.m[0][2] - R.m[2][0], R.m[1][0] - R.m[0][1]};
  if (c >= 0.0) {
    const double theta = std::acos(c);
    if (theta < 1e-4) return scale(0.5 * (1.0 + theta * theta / 6.0), v);
    return scale(0.5 * theta / std::sin(theta), v);
  }
  const double theta = std::atan2(0.5 * std::sqrt(dot(v, v)), c);  // NaN in, NaN out
  int big = (R.m[1][1] > R.m[0][0]) ? 1 : 0;
  if (R.m[2][2] > R.m[big][big]) big = 2;
  const double k = 1.0 - c;  // in [1, 2]
  const double n_big = std::sqrt(std::fmax((R.m[big][big] - c) / k, 0.0));
  Vec3 n;
  for (int i = 0; i < 3; ++i) n[i] = i == big ? n_big : (R.m[i][big] + R.m[big][i]) / (2.0 * k * n_big);
  if (v[big] < 0) n = scale(-1.0, n);
  return scale(theta, n);
}

// Quaternion (x, y, z, w) of a rotation matrix (Eigen's and Pinocchio's algorithm).
inline std::array<double, 4> quat_from_matrix(const Mat3& R) {
  std::array<double, 4> q;
  const double tr = R.m[0][0] + R.m[1][1] + R.m[2][2];
  if (tr > 0) {
    double t = std::sqrt(tr + 1.0);
    q[3] = 0.5 * t;
    t = 0.5 / t;
    q[0] = (R.m[2][1] - R.m[1][2]) * t;
    q[1] = (R.m[0][2] - R.m[2][0]) * t;
    q[2] = (R.m[1][0] - R.m[0][1]) * t;
  } else {
    int i = 0;
    if (R.m[1][1] > R.m[0][0]) i = 1;
    if (R.m[2][2] > R.m[i][i]) i = 2;
    const int j = (i + 1) % 3, k = (j + 1) % 3;
    double t = std::sqrt(R.m[i][i] - R.m[j][j] - R.m[k][k] + 1.0);
    q[i] = 0.5 * t;
    t = 0.5 / t;
    q[3] = (R.m[k][j] - R.m[j][k]) * t;
    q[j] = (R.m[j][i] + R.m[i][j]) * t;
    q[k] = (R.m[k][i] + R.m[i][k]) * t;
  }
  return q;
}

inline Mat3 matrix_from_quat(double x, double y, double z, double w) {
  Mat3 R;
  R.m[0][0] = 1 - 2 * (y * y + z * z);
  R.m[0][1] = 2 * (x * y - z * w);
  R.m[0][2] = 2 * (x * z + y * w);
  R.m[1][0] = 2 * (x * y + z * w);
  R.m[1][1] = 1 - 2 * (x * x + z * z);
  R.m[1][2] = 2 * (y * z - x * w);
  R.m[2][0] = 2 * (x * z - y * w);
  R.m[2][1] = 2 * (y * z + x * w);
  R.m[2][2] = 1 - 2 * (x * x + y * y);
  return R;
}

enum JointType { kFreeFlyer = 0, kRevolute = 1, kPrismatic = 2 };

struct Joint {
  int parent = 0;  // joint index (0: the universe)
  int type = kRevolute;
  Vec3 axis = {0, 0, 1};  // revolute, prismatic: unit axis in the joint frame
  SE3 placement;          // in the parent joint's frame
  int iq = 0, iv = 0;     // first configuration and velocity index
  double mass = 0.0;      // the body carried by the joint
  Vec3 lever = {0, 0, 0}; // its centre of mass in the joint frame
};

struct Frame {
  int parent = 0;  // joint
  SE3 placement;   // in the joint's frame
};

struct Model {
  int nq = 0, nv = 0;
  std::vector<Joint> joints;  // [0] is the universe
  std::vector<Frame> frames;
  double mass = 0.0;

  void finish() {
    mass = 0.0;
    for (size_t j = 1; j < joints.size(); ++j) {
      if (joints[j].parent < 0 || joints[j].parent >= static_cast<int>(j))
        throw std::invalid_argument("joints must be listed parents first");
      mass += joints[j].mass;
    }
    for (const Frame& f : frames)
      if (f.parent < 0 || f.parent >= static_cast<int>(joints.size()))
        throw std::invalid_argument("frame parent joint out of range");
  }
  int dofs(int j) const { return joints[j].type == kFreeFlyer ? 6 : 1; }
};

struct Data {
  std::vector<SE3> oMi;
  std::vector<Vec3> sub_mass_com;  // sum of m c over the joint's subtree (world)
  std::vector<double> sub_mass;
  Vec3 com = {0, 0, 0};
  explicit Data(const Model& model)
      : oMi(model.joints.size()), sub_mass_com(model.joints.size()), sub_mass(model.joints.size()) {}
};

// Placements of every joint and the CoM at configuration q (Pinocchio layout: a free flyer takes
// (x, y, z, qx, qy, qz, qw)).
inline void forward(const Model& model, Data& data, const double* q) {
  const size_t n = model.joints.size();
  data.oMi[0] = SE3{};
  for (size_t j = 1; j < n; ++j) {
    const Joint& J = model.joints[j];
    SE3 M;
    if (J.type == kFreeFlyer) {
      const double* c = q + J.iq;
      M.p = {c[0], c[1], c[2]};
      M.R = matrix_from_quat(c[3], c[4], c[5], c[6]);
    } else if (J.type == kRevolute) {
      M.R = exp3(scale(q[J.iq], J.axis));
    } else {
      M.p = scale(q[J.iq], J.axis);
    }
    data.oMi[j] = compose(compose(data.oMi[J.parent], J.placement), M);
  }
  // the universe's own inertia (bodies fixed to the world) is not the robot's: Pinocchio's CoM leaves it out
  data.sub_mass[0] = 0.0;
  data.sub_mass_com[0] = {0.0, 0.0, 0.0};
  for (size_t j = 1; j < n; ++j) {
    data.sub_mass[j] = model.joints[j].mass;
    const SE3& M = data.oMi[j];
    data.sub_mass_com[j] = scale(model.joints[j].mass, add(mul(M.R, model.joints[j].lever), M.p));
  }
  for (size_t j = n - 1; j >= 1; --j) {
    const int p = model.joints[j].parent;
    data.sub_mass[p] += data.sub_mass[j];
    data.sub_mass_com[p] = add(data.sub_mass_com[p], data.sub_mass_com[j]);
  }
  data.com = scale(1.0 / model.mass, data.sub_mass_com[0]);
}

inline SE3 frame_placement(const Model& model, const Data& data, int fid) {
  const Frame& F = model.frames.at(fid);
  return compose(data.oMi[F.parent], F.placement);
}

// Columns of joint j's motion at a world point p: out(lin, ang) per joint dof, written into J (6 x nv, row
// major) at the joint's velocity columns. lin = velocity of the point, ang = angular velocity, world axes.
inline void joint_columns(const Model& model, const Data& data, int j, const Vec3& p, double* J, int rows_lin,
                          int rows_ang, int ld) {
  const Joint& Jt = model.joints[j];
  const SE3& M = data.oMi[j];
  auto put = [&](int col, const Vec3& lin, const Vec3& ang) {
    for (int r = 0; r < 3; ++r) {
      if (rows_lin >= 0) J[(rows_lin + r) * ld + col] = lin[r];
      if (rows_ang >= 0) J[(rows_ang + r) * ld + col] = ang[r];
    }
  };
  const Vec3 rel = sub(p, M.p);
  if (Jt.type == kFreeFlyer) {
    for (int k = 0; k < 3; ++k) {
      const Vec3 e = M.R.col(k);
      put(Jt.iv + k, e, {0, 0, 0});
      put(Jt.iv + 3 + k, cross(e, rel), e);
    }
  } else if (Jt.type == kRevolute) {
    const Vec3 a = mul(M.R, Jt.axis);
    put(Jt.iv, cross(a, rel), a);
  } else {
    put(Jt.iv, mul(M.R, Jt.axis), {0, 0, 0});
  }
}

// (6, nv) LOCAL_WORLD_ALIGNED Jacobian of frame fid (row-major, zeroed first).
inline void frame_jacobian(const Model& model, const Data& data, int fid, double* J) {
  const Frame& F = model.frames.at(fid);
  const Vec3 p = frame_placement(model, data, fid).p;
  for (int i = 0; i < 6 * model.nv; ++i) J[i] = 0.0;
  for (int j = F.parent; j > 0; j = model.joints[j].parent) joint_columns(model, data, j, p, J, 0, 3, model.nv);
}

// (3, nv) Jacobian of the CoM (row-major): each joint moves its subtree's CoM as a point of its own, weighted
// by the subtree's share of the mass.
inline void com_jacobian(const Model& model, const Data& data, double* J) {
  const int nv = model.nv;
  for (int i = 0; i < 3 * nv; ++i) J[i] = 0.0;
  for (size_t j = 1; j < model.joints.size(); ++j) {
    const double m = data.sub_mass[j];
    if (m <= 0.0) continue;
    const Joint& Jt = model.joints[j];
    const SE3& M = data.oMi[j];
    const double w = m / model.mass;
    const Vec3 rel = sub(scale(1.0 / m, data.sub_mass_com[j]), M.p);
    auto put = [&](int col, const Vec3& lin) {
      for (int r = 0; r < 3; ++r) J[r * nv + col] = w * lin[r];
    };
    if (Jt.type == kFreeFlyer) {
      for (int k = 0; k < 3; ++k) {
        const Vec3 e = M.R.col(k);
        put(Jt.iv + k, e);
        put(Jt.iv + 3 + k, cross(e, rel));
      }
    } else if (Jt.type == kRevolute) {
      put(Jt.iv, cross(mul(M.R, Jt.axis), rel));
    } else {
      put(Jt.iv, mul(M.R, Jt.axis));
    }
  }
}

// One force f applied at world point r on the body of joint `joint`.
struct PointForce {
  int joint;
  Vec3 f, r;
};

// Generalised forces (nv) that hold the configuration of the last forward() still against gravity (g, the
// gravity vector) and the given external forces: tau = g(q) - sum J^T f (Pinocchio's rnea at zero velocity
// and acceleration with these external forces). Free-flyer rows in its local frame.
inline void static_forces(const Model& model, const Data& data, const Vec3& gravity,
                          const std::vector<PointForce>& loads, double* tau) {
  const size_t n = model.joints.size();
  // per joint: sum of forces F and of r x F over its subtree, gravity at each body's CoM included
  std::vector<Vec3> F(n), T(n);
  for (size_t j = 1; j < n; ++j) {  // F[0], T[0]: the universe, which no joint moves (zero)
    F[j] = scale(model.joints[j].mass, gravity);
    const SE3& M = data.oMi[j];
    const Vec3 cj = add(mul(M.R, model.joints[j].lever), M.p);
    T[j] = cross(cj, F[j]);
  }
  for (const PointForce& L : loads) {
    F.at(L.joint) = add(F[L.joint], L.f);
    T[L.joint] = add(T[L.joint], cross(L.r, L.f));
  }
  for (size_t j = n - 1; j >= 1; --j) {
    const int p = model.joints[j].parent;
    F[p] = add(F[p], F[j]);
    T[p] = add(T[p], T[j]);
  }
  for (size_t j = 1; j < n; ++j) {
    const Joint& J = model.joints[j];
    const SE3& M = data.oMi[j];
    const Vec3 moment = sub(T[j], cross(M.p, F[j]));  // about the joint origin
    if (J.type == kFreeFlyer) {
      const Vec3 fl = mul_t(M.R, F[j]), ml = mul_t(M.R, moment);
      for (int k = 0; k < 3; ++k) {
        tau[J.iv + k] = -fl[k];
        tau[J.iv + 3 + k] = -ml[k];
      }
    } else if (J.type == kRevolute) {
      tau[J.iv] = -dot(mul(M.R, J.axis), moment);
    } else {
      tau[J.iv] = -dot(mul(M.R, J.axis), F[j]);
    }
  }
}

// The ground force f (world) acting at the ZMP p = (px, py), carried by the support foot alone (support 1: the
// left sole, 2: the right) at its sole's height, or in double support (0) shared between the soles by where p
// lies along the segment between their origins o_l, o_r (left share alpha clipped to [0, 1], 1/2 for coincident
// soles), each share acting at its sole origin plus the offset of p from the shares' weighted point
// (walker.control.compliance.split_between_feet). Appends the loaded feet's forces to `loads`.
inline void ground_loads(const Vec3& o_l, const Vec3& o_r, int joint_l, int joint_r, int support, double px,
                         double py, const Vec3& f, std::vector<PointForce>& loads) {
  if (support == 1 || support == 2) {
    const Vec3& o = support == 1 ? o_l : o_r;
    loads.push_back({support == 1 ? joint_l : joint_r, f, {px, py, o[2]}});
    return;
  }
  const double sx = o_l[0] - o_r[0], sy = o_l[1] - o_r[1];
  const double n2 = sx * sx + sy * sy;
  const double alpha = n2 < 1e-12 ? 0.5 : clip(((px - o_r[0]) * sx + (py - o_r[1]) * sy) / n2, 0.0, 1.0);
  const double beta = 1.0 - alpha;
  const double off_x = px - (alpha * o_l[0] + beta * o_r[0]), off_y = py - (alpha * o_l[1] + beta * o_r[1]);
  if (alpha > 0.0) loads.push_back({joint_l, scale(alpha, f), {o_l[0] + off_x, o_l[1] + off_y, o_l[2]}});
  if (beta > 0.0) loads.push_back({joint_r, scale(beta, f), {o_r[0] + off_x, o_r[1] + off_y, o_r[2]}});
}

}  // namespace walker
