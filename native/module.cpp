// walker._native: the whole-body IK, the servo-target stage and the estimator's floating-base kinematics (ik.hpp,
// servo.hpp, base.hpp) for Python (pybind11). walker/kinematics/ik.py, walker/control/servo_targets.py and
// walker/estimation/base.py are the only callers: they validate configs and map names to indices; this file checks
// array shapes and hands over. Errors are ValueError (std::invalid_argument)
// naming the argument; the Python side re-raises them as ConfigError.
#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "base.hpp"
#include "ik.hpp"
#include "servo.hpp"

namespace py = pybind11;

namespace {

using walker::IKGoal;
using walker::IKMaps;
using walker::IKSolver;
using walker::Vec;
using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using ConstVec = Eigen::Ref<const Vec>;

std::string shape_of(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += std::to_string(a.shape(i)) + (a.ndim() == 1 ? "," : (i + 1 < a.ndim() ? ", " : ""));
  return s + ")";
}

// The doubles of `a`, which must have shape `shape` and finite entries.
const double* doubles(const Array& a, std::initializer_list<py::ssize_t> shape, const char* name) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  py::ssize_t k = 0, size = 1;
  for (py::ssize_t n : shape) {
    ok = ok && a.shape(k++) == n;
    size *= n;
  }
  if (!ok) {
    std::string want = "(";
    k = 0;
    for (py::ssize_t n : shape) want += std::to_string(n) + (shape.size() == 1 ? "," : (++k < static_cast<py::ssize_t>(shape.size()) ? ", " : ""));
    throw std::invalid_argument(std::string(name) + " must have shape " + want + "), got " + shape_of(a));
  }
  const double* p = a.data();
  for (py::ssize_t i = 0; i < size; ++i)
    if (!std::isfinite(p[i])) throw std::invalid_argument(std::string(name) + " must be finite");
  return p;
}

// A 1-D array's doubles in place (cheaper per call than pybind11's Eigen::Ref caster); n >= 0: the number of entries
// it must have, n < 0: at least -n.
Eigen::Map<const Vec> vec(const Array& a, Eigen::Index n, const char* name) {
  const Eigen::Index size = a.ndim() == 1 ? static_cast<Eigen::Index>(a.shape(0)) : -1;
  if (n >= 0 && size != n)
    throw std::invalid_argument(std::string(name) + " must have shape (" + std::to_string(n) + ",), got " +
                                shape_of(a));
  if (n < 0 && size < -n)
    throw std::invalid_argument(std::string(name) + " must have at least " + std::to_string(-n) +
                                " entries (x, y), got shape " + shape_of(a));
  return Eigen::Map<const Vec>(a.data(), size);
}

IKGoal goal_of(const Array& com, const Array& left, const Array& right, const py::object& torso) {
  IKGoal goal;
  const double* c = doubles(com, {3}, "IKTarget.com");
  goal.com = Eigen::Vector3d(c[0], c[1], c[2]);
  goal.left = Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(doubles(left, {4, 4}, "IKTarget.left_sole"));
  goal.right =
      Eigen::Map<const Eigen::Matrix<double, 4, 4, Eigen::RowMajor>>(doubles(right, {4, 4}, "IKTarget.right_sole"));
  if (!torso.is_none()) {
    const Array R = torso.cast<Array>();
    goal.torso = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(doubles(R, {3, 3}, "IKTarget torso rotation"));
  }
  return goal;
}

template <typename T>
std::vector<T> list(const py::dict& maps, const char* key) {
  if (!maps.contains(key)) throw std::invalid_argument(std::string("IK maps: missing '") + key + "'");
  return maps[key].cast<std::vector<T>>();
}

double number(const py::dict& maps, const char* key) {
  if (!maps.contains(key)) throw std::invalid_argument(std::string("IK maps: missing '") + key + "'");
  return maps[key].cast<double>();
}

IKMaps maps_of(const py::dict& d) {
  IKMaps m;
  m.fid_left = static_cast<int>(number(d, "fid_left"));
  m.fid_right = static_cast<int>(number(d, "fid_right"));
  m.fid_torso = static_cast<int>(number(d, "fid_torso"));
  m.cols = list<int>(d, "cols");
  m.dep_pairs = list<std::pair<int, int>>(d, "dep_pairs");
  m.expand_from = list<int>(d, "expand_from");
  m.held = list<int>(d, "held");
  m.held_value = list<double>(d, "held_value");
  m.reps = list<int>(d, "reps");
  m.lo = list<double>(d, "lo");
  m.hi = list<double>(d, "hi");
  m.dependents = list<int>(d, "dependents");
  m.dep_rep = list<int>(d, "dep_rep");
  m.posture_q = list<int>(d, "posture_q");
  m.posture_target = list<double>(d, "posture_target");
  m.posture_red = list<int>(d, "posture_red");
  m.weight_com = number(d, "weight_com");
  m.weight_sole = number(d, "weight_sole");
  m.weight_torso = number(d, "weight_torso");
  m.weight_posture = number(d, "weight_posture");
  m.damping = number(d, "damping");
  m.lm_damping = number(d, "lm_damping");
  m.tolerance_position = number(d, "tolerance_position");
  m.tolerance_orientation = number(d, "tolerance_orientation");
  m.max_joint_step = number(d, "max_joint_step");
  return m;
}

py::array_t<double> array_of(const Eigen::Ref<const Vec>& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

walker::FootLoads loads_of(double share_left, double share_right, double lx, double ly, double rx, double ry) {
  walker::FootLoads loads;
  loads.share_left = share_left;
  loads.share_right = share_right;
  loads.cop_left = Eigen::Vector2d(lx, ly);
  loads.cop_right = Eigen::Vector2d(rx, ry);
  return loads;
}

Eigen::Vector2d xy(const Array& a, const char* name) {
  const auto v = vec(a, -2, name);
  return Eigen::Vector2d(v[0], v[1]);
}

// A new C-ordered array of `rows` x `cols` (cols 0: 1-D) doubles copied from `data`.
py::array_t<double> array_of(const double* data, py::ssize_t rows, py::ssize_t cols) {
  py::array_t<double> out = cols ? py::array_t<double>({rows, cols}) : py::array_t<double>(rows);
  std::copy(data, data + rows * (cols ? cols : 1), out.mutable_data());
  return out;
}

}  // namespace

PYBIND11_MODULE(_native, m) {
  m.doc() = "The whole-body IK and the servo-target stage of the walker, over Pinocchio and ProxQP (native/)";
  m.attr("PINOCCHIO_VERSION") = walker::pinocchio_version();
  m.attr("PROXSUITE_VERSION") = walker::proxsuite_version();

  py::class_<IKSolver>(m, "IKSolver", "The whole-body IK's solve loop (native/ik.hpp)")
      .def(py::init([](const std::string& model, const py::dict& maps) {
             return std::make_unique<IKSolver>(model, maps_of(maps));
           }),
           py::arg("model"), py::arg("maps"),
           "model: pinocchio.Model.saveToString(); maps: the reduced variables, limits, posture and weights")
      .def_property_readonly("nq", &IKSolver::nq)
      .def_property_readonly("nv", &IKSolver::nv)
      .def_property_readonly("n_reduced", &IKSolver::n_reduced)
      .def_property_readonly("q", [](const IKSolver& ik) { return array_of(ik.q()); }, "the warm start (a copy)")
      .def("reset", [](IKSolver& ik, const Array& q) { ik.reset(vec(q, ik.nq(), "q")); }, py::arg("q"))
      .def("state", [](const IKSolver& ik) {
             py::list history;
             for (const Vec& h : ik.history()) history.append(array_of(h));
             return py::make_tuple(array_of(ik.q()), history);
           }, "(warm start, converged history): what a copy needs")
      .def("set_state", [](IKSolver& ik, const ConstVec& q, const std::vector<Vec>& history) {
             ik.set_state(q, history);
           }, py::arg("q"), py::arg("history"))
      .def(
          "solve",
          [](IKSolver& ik, const Array& com, const Array& left, const Array& right, const py::object& torso,
             int iterations, bool extrapolate) {
            if (iterations < 0) throw std::invalid_argument("iterations must be >= 0");
            const IKGoal goal = goal_of(com, left, right, torso);
            const walker::IKOutcome out = ik.solve(goal, iterations, extrapolate);
            const Eigen::Index nj = out.q.size() - 7;
            return py::make_tuple(array_of(out.q), array_of(out.q.tail(nj)), array_of(out.e), array_of(out.e_posture),
                                  out.taken, out.constrained, out.converged);
          },
          py::arg("com"), py::arg("left_sole"), py::arg("right_sole"), py::arg("torso"), py::arg("iterations"),
          py::arg("extrapolate"),
          "(q, joint targets, task errors (18,), posture errors, iterations, constrained steps, converged); soles as "
          "(4, 4) homogeneous placements, torso a (3, 3) rotation or None (upright, yaw free)")
      .def(
          "step_problem",
          [](IKSolver& ik, const Array& com, const Array& left, const Array& right, const py::object& torso) {
            const walker::StepProblem p = ik.step_problem(goal_of(com, left, right, torso));
            py::dict out;
            out["Ar"] = p.Ar;
            out["b"] = array_of(p.b);
            out["H"] = p.H;
            out["g"] = array_of(p.g);
            out["cost"] = p.cost;
            out["lb"] = array_of(p.lb);
            out["ub"] = array_of(p.ub);
            return out;
          },
          py::arg("com"), py::arg("left_sole"), py::arg("right_sole"), py::arg("torso"),
          "the step problem at the warm start: Ar = diag(s) A M, b = diag(s) e, the damped normal equations H, g, "
          "the weighted squared error, the step bounds lb, ub")
      .def("expand", [](const IKSolver& ik, const Array& u) { return ik.expand(vec(u, ik.n_reduced(), "u")); },
           py::arg("u"), "M u")
      .def(
          "sole_origins",
          [](IKSolver& ik, const Array& q) {
            const Eigen::Matrix<double, 2, 3, Eigen::RowMajor> o = ik.sole_origins(vec(q, ik.nq(), "q"));
            py::array_t<double> out({2, 3});
            std::copy(o.data(), o.data() + 6, out.mutable_data());
            return out;
          },
          py::arg("q"), "(2, 3) world positions of the left and right sole origins at q (the IK's kinematics)")
      .def(
          "sole_xy",
          [](IKSolver& ik, const Array& q) {
            const Eigen::Matrix<double, 2, 3, Eigen::RowMajor> o = ik.sole_origins(vec(q, ik.nq(), "q"));
            return py::make_tuple(o(0, 0), o(0, 1), o(1, 0), o(1, 1));
          },
          py::arg("q"), "(left x, left y, right x, right y) of sole_origins(q), as floats")
      .def_property("jacobians_at_result", &IKSolver::jacobians_at_result, &IKSolver::set_jacobians_at_result,
                    "a solve evaluates its result with the Jacobians too (the servo stage reads them)");

  py::class_<walker::BaseKinematics>(m, "BaseKinematics",
                                     "The estimator's floating-base kinematics (native/base.hpp)")
      .def(py::init([](const std::string& model, int imu, int left, int right) {
             return std::make_unique<walker::BaseKinematics>(model, imu, left, right);
           }),
           py::arg("model"), py::arg("imu"), py::arg("left_sole"), py::arg("right_sole"),
           "model: pinocchio.Model.saveToString(); the IMU's and the soles' frame ids")
      .def_property_readonly("n_points", &walker::BaseKinematics::n_points)
      .def_property_readonly("n_joints", &walker::BaseKinematics::n_joints)
      .def(
          "set_points",
          [](walker::BaseKinematics& b, const std::vector<int>& side, const std::vector<int>& frame,
             const Array& offsets) {
            const auto n = static_cast<py::ssize_t>(side.size());
            const double* o = n ? doubles(offsets, {n, 3}, "offsets") : nullptr;
            std::vector<Eigen::Vector3d> offset(side.size());
            for (py::ssize_t i = 0; i < n; ++i) offset[i] = Eigen::Vector3d(o[3 * i], o[3 * i + 1], o[3 * i + 2]);
            b.set_points(side, frame, offset);
          },
          py::arg("side"), py::arg("frame"), py::arg("offsets"),
          "per point: side 0 / 1 (rigid on the left / right sole at its row of offsets (n, 3), sole frame) or -1 (the "
          "origin of frame `frame`)")
      .def(
          "update",
          [](walker::BaseKinematics& b, const Array& joints, const Array& quat, int support, const Array& p_sole) {
            if (quat.ndim() != 1 || quat.shape(0) != 4)
              throw std::invalid_argument("quaternion must have 4 entries (w, x, y, z), got shape " + shape_of(quat));
            const double* w = quat.data();
            const Eigen::Vector4d q(w[0], w[1], w[2], w[3]);
            const double n2 = q.squaredNorm();
            if (!(n2 > 1e-18) || !std::isfinite(n2))  // also false for NaN
              throw std::invalid_argument("quaternion [" + std::to_string(w[0]) + ", " + std::to_string(w[1]) + ", " +
                                          std::to_string(w[2]) + ", " + std::to_string(w[3]) +
                                          "] cannot be normalised");
            const auto p = vec(p_sole, 3, "p_world_sole");
            walker::BasePose out;
            b.update(vec(joints, b.n_joints(), "joints"), q, support, Eigen::Vector3d(p[0], p[1], p[2]), out);
            return py::make_tuple(array_of(out.R.data(), 3, 3), array_of(out.p.data(), 3, 0),
                                  array_of(out.com.data(), 3, 0), array_of(out.sole[0].data(), 4, 4),
                                  array_of(out.sole[1].data(), 4, 4),
                                  array_of(out.points.data(), out.points.rows(), 3));
          },
          py::arg("joints"), py::arg("quat_wxyz"), py::arg("support"), py::arg("p_world_sole"),
          "(R_world_base (3, 3), p_world_base (3,), CoM (3,), left sole (4, 4), right sole (4, 4), points (n, 3)), "
          "world frame, with sole `support` (0 left, 1 right) at p_world_sole");

  m.def(
      "box_qp",
      [](const Eigen::Ref<const walker::Mat>& H, const ConstVec& g, const ConstVec& lb, const ConstVec& ub) {
        return walker::box_qp(H, g, lb, ub);
      },
      py::arg("H"), py::arg("g"), py::arg("lb"), py::arg("ub"),
      "argmin 1/2 u^T H u - g^T u s.t. lb <= u <= ub (ProxQP, dense, box constraints): the IK's bounded step");

  py::class_<walker::ServoStage>(m, "ServoStage", "The servo targets from the IK's solution (native/servo.hpp)")
      .def(py::init([](const std::optional<Vec>& lag_gain, double dt, const std::optional<Vec>& inv_kp,
                       const std::vector<std::pair<int, int>>& pairs, double share, double gravity, double com_height,
                       double mass, int fid_left, int fid_right, int n_joints) {
             walker::ServoConstants c;
             if (lag_gain) c.lag_gain = *lag_gain;
             c.dt = dt;
             if (inv_kp) c.inv_kp = *inv_kp;
             c.pairs = pairs;
             c.share = share;
             c.gravity = gravity;
             c.com_height = com_height;
             c.mass = mass;
             c.fid_left = fid_left;
             c.fid_right = fid_right;
             return std::make_unique<walker::ServoStage>(std::move(c), n_joints);
           }),
           py::arg("lag_gain"), py::arg("dt"), py::arg("inv_kp"), py::arg("pairs"), py::arg("share"),
           py::arg("gravity"), py::arg("com_height"), py::arg("mass"), py::arg("fid_left"), py::arg("fid_right"),
           py::arg("n_joints"), "lag_gain, inv_kp: (n_joints,) or None (no such term)")
      .def_property(
          "previous",
          [](const walker::ServoStage& s) -> py::object {
            if (!s.previous()) return py::none();
            return array_of(*s.previous());
          },
          [](walker::ServoStage& s, const std::optional<Vec>& previous) { s.set_previous(previous); },
          "the last tick's IK joint targets (the velocity term's), or None")
      .def(
          "targets",
          [](walker::ServoStage& s, IKSolver& ik, const Array& q, const Array& zmp, const Array& com,
             double share_left, double share_right, double lx, double ly, double rx, double ry) {
            return s.targets(ik, vec(q, ik.nq(), "q"), xy(zmp, "zmp"), xy(com, "com"),
                             loads_of(share_left, share_right, lx, ly, rx, ry));
          },
          py::arg("ik"), py::arg("q"), py::arg("zmp"), py::arg("com"), py::arg("share_left"), py::arg("share_right"),
          py::arg("cop_left_x"), py::arg("cop_left_y"), py::arg("cop_right_x"), py::arg("cop_right_y"),
          "q[7:] + lag_gain (q[7:] - previous) / dt + share tau / kp (n_joints,)")
      .def(
          "generalized",
          [](walker::ServoStage& s, IKSolver& ik, const Array& q, const Array& zmp, const Array& com,
             double share_left, double share_right, double lx, double ly, double rx, double ry) {
            return s.generalized(ik, vec(q, ik.nq(), "q"), xy(zmp, "zmp"), xy(com, "com"),
                                 loads_of(share_left, share_right, lx, ly, rx, ry));
          },
          py::arg("ik"), py::arg("q"), py::arg("zmp"), py::arg("com"), py::arg("share_left"), py::arg("share_right"),
          py::arg("cop_left_x"), py::arg("cop_left_y"), py::arg("cop_right_x"), py::arg("cop_right_y"),
          "g(q) - sum_i J_i^T w_i (nv,): the static generalised forces of the stage's torques");
}
