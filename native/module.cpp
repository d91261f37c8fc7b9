// walker._native: the compiled kernels of the walker's control tick (pybind11). Python builds the inputs
// (walker/kinematics/native.py); nothing here knows a robot or a simulator.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "bind_estimator.hpp"
#include "bind_feet.hpp"
#include "bind_lipm.hpp"
#include "bind_servo.hpp"
#include "ik.hpp"
#include "kinematics.hpp"
#include "servo.hpp"

namespace py = pybind11;
using walker::Mat3;
using walker::SE3;
using walker::Vec3;

namespace {

using walker::arrays::Array;
using walker::arrays::array_of;
using walker::arrays::IntArray;
using walker::arrays::mat3;
using walker::arrays::need;
using walker::arrays::vec;
using walker::arrays::vec3;

SE3 se3(const Array& R, const Array& p, py::ssize_t k) {
  SE3 M;
  const double* r = R.data() + 9 * k;
  const double* t = p.data() + 3 * k;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) M.R.m[i][j] = r[3 * i + j];
    M.p[i] = t[i];
  }
  return M;
}

// joints: parents (nj), types (nj), axes (nj, 3), placement rotations (nj, 3, 3) and translations (nj, 3),
// iq, iv (nj), masses (nj), levers (nj, 3); frames: parents (nf), rotations (nf, 3, 3), translations (nf, 3)
walker::Model make_model(int nq, int nv, const IntArray& parents, const IntArray& types, const Array& axes,
                         const Array& R, const Array& p, const IntArray& iq, const IntArray& iv,
                         const Array& masses, const Array& levers, const IntArray& frame_parents,
                         const Array& frame_R, const Array& frame_p) {
  const py::ssize_t nj = parents.size(), nf = frame_parents.size();
  need(types, {nj}, "types");
  need(axes, {nj, 3}, "axes");
  need(R, {nj, 3, 3}, "rotations");
  need(p, {nj, 3}, "translations");
  need(iq, {nj}, "iq");
  need(iv, {nj}, "iv");
  need(masses, {nj}, "masses");
  need(levers, {nj, 3}, "levers");
  need(frame_R, {nf, 3, 3}, "frame rotations");
  need(frame_p, {nf, 3}, "frame translations");
  walker::Model model;
  model.nq = nq;
  model.nv = nv;
  for (py::ssize_t j = 0; j < nj; ++j) {
    walker::Joint J;
    J.parent = parents.data()[j];
    J.type = types.data()[j];
    J.axis = {axes.data()[3 * j], axes.data()[3 * j + 1], axes.data()[3 * j + 2]};
    J.placement = se3(R, p, j);
    J.iq = iq.data()[j];
    J.iv = iv.data()[j];
    J.mass = masses.data()[j];
    J.lever = {levers.data()[3 * j], levers.data()[3 * j + 1], levers.data()[3 * j + 2]};
    if (j > 0 && J.type != walker::kFreeFlyer && J.type != walker::kRevolute && J.type != walker::kPrismatic)
      throw py::value_error("joint type must be 0 (free flyer), 1 (revolute) or 2 (prismatic)");
    model.joints.push_back(J);
  }
  for (py::ssize_t f = 0; f < nf; ++f) model.frames.push_back({frame_parents.data()[f], se3(frame_R, frame_p, f)});
  model.finish();
  return model;
}

std::vector<walker::PointForce> loads_of(const IntArray& joints, const Array& forces, const Array& points) {
  const py::ssize_t n = joints.size();
  need(forces, {n, 3}, "forces");
  need(points, {n, 3}, "points");
  std::vector<walker::PointForce> loads;
  for (py::ssize_t i = 0; i < n; ++i) {
    const double *f = forces.data() + 3 * i, *r = points.data() + 3 * i;
    loads.push_back({joints.data()[i], {f[0], f[1], f[2]}, {r[0], r[1], r[2]}});
  }
  return loads;
}

// Model + Data: the kinematics at one configuration (tests hold it to Pinocchio's)
struct Kinematics {
  walker::Model model;
  walker::Data data;
  explicit Kinematics(walker::Model m) : model(std::move(m)), data(model) {}
  void forward(const Array& q) {
    need(q, {model.nq}, "q");
    walker::forward(model, data, q.data());
  }
  Array frame_jacobian(int fid) const {
    Array J({6, model.nv});
    walker::frame_jacobian(model, data, fid, J.mutable_data());
    return J;
  }
  Array com_jacobian() const {
    Array J({3, model.nv});
    walker::com_jacobian(model, data, J.mutable_data());
    return J;
  }
  Array static_forces(const Array& gravity, const IntArray& joints, const Array& forces, const Array& points) const {
    Array tau(model.nv);
    walker::static_forces(model, data, vec3(gravity, "gravity"), loads_of(joints, forces, points), tau.mutable_data());
    return tau;
  }
};

walker::IKMaps make_maps(const py::dict& d) {
  walker::IKMaps m;
  auto ints = [&](const char* k) { return vec<int>(d[k].cast<IntArray>()); };
  auto dbls = [&](const char* k) { return vec<double>(d[k].cast<Array>()); };
  m.cols = ints("cols");
  m.expand_from = ints("expand_from");
  m.held = ints("held");
  m.held_value = dbls("held_value");
  m.reps = ints("reps");
  m.lo = dbls("lo");
  m.hi = dbls("hi");
  m.dependents = ints("dependents");
  m.dep_rep = ints("dep_rep");
  // each coupled follower's Jacobian column (its velocity index, 6 + joint) adds to its group's reduced column
  const std::vector<int> dep_red = ints("dep_red");
  if (dep_red.size() != m.dependents.size()) throw py::value_error("dep_red and dependents differ in length");
  for (size_t i = 0; i < dep_red.size(); ++i) m.dep_pairs.emplace_back(dep_red[i], 6 + m.dependents[i]);
  m.posture_q = ints("posture_q");
  m.posture_target = dbls("posture_target");
  m.posture_red = ints("posture_red");
  m.row_scale = dbls("row_scale");
  m.row_scale_yaw_free = dbls("row_scale_yaw_free");
  m.weight_posture = d["weight_posture"].cast<double>();
  m.damping = d["damping"].cast<double>();
  m.lm_damping = d["lm_damping"].cast<double>();
  m.tol_p = d["tolerance_position"].cast<double>();
  m.tol_r = d["tolerance_orientation"].cast<double>();
  m.max_joint_step = d["max_joint_step"].cast<double>();
  m.fid_l = d["fid_l"].cast<int>();
  m.fid_r = d["fid_r"].cast<int>();
  m.fid_t = d["fid_t"].cast<int>();
  if (m.row_scale.size() != 18 || m.row_scale_yaw_free.size() != 18) throw py::value_error("row scales need 18 rows");
  if (m.posture_red.size() != 0 && m.posture_red.size() != m.posture_target.size())
    throw py::value_error("posture_red and posture_target differ in length");
  return m;
}

}  // namespace

PYBIND11_MODULE(_native, m) {
  m.doc() =
      "Compiled kernels of the walker's control tick (kinematics, whole-body IK, state estimator, LIPM "
      "observer and preview, foot-mass terms).";
  py::class_<walker::Model>(m, "Model")
      .def(py::init(&make_model), py::arg("nq"), py::arg("nv"), py::arg("parents"), py::arg("types"),
           py::arg("axes"), py::arg("rotations"), py::arg("translations"), py::arg("iq"), py::arg("iv"),
           py::arg("masses"), py::arg("levers"), py::arg("frame_parents"), py::arg("frame_rotations"),
           py::arg("frame_translations"))
      .def_readonly("nq", &walker::Model::nq)
      .def_readonly("nv", &walker::Model::nv)
      .def_readonly("mass", &walker::Model::mass);

  py::class_<Kinematics>(m, "Kinematics")
      .def(py::init<walker::Model>())
      .def("forward", &Kinematics::forward, py::arg("q"))
      .def("com", [](const Kinematics& k) { return array_of(k.data.com); })
      .def("frame_placement",
           [](const Kinematics& k, int fid) {
             const SE3 M = walker::frame_placement(k.model, k.data, fid);
             return py::make_tuple(array_of(M.R), array_of(M.p));
           })
      .def("frame_jacobian", &Kinematics::frame_jacobian, py::arg("fid"))
      .def("com_jacobian", &Kinematics::com_jacobian)
      .def("static_forces", &Kinematics::static_forces, py::arg("gravity"), py::arg("joints"), py::arg("forces"),
           py::arg("points"));

  m.def(
      "box_qp",
      [](const Array& H, const Array& g, const Array& lb, const Array& ub) {
        const py::ssize_t n = g.size();
        need(H, {n, n}, "H");
        need(lb, {n}, "lb");
        need(ub, {n}, "ub");
        std::vector<double> u(n);
        const bool active = walker::box_qp(vec<double>(H), vec<double>(g), vec<double>(lb), vec<double>(ub), u,
                                           static_cast<int>(n));
        Array out(n);
        std::copy(u.begin(), u.end(), out.mutable_data());
        return py::make_tuple(out, active);
      },
      py::arg("H"), py::arg("g"), py::arg("lb"), py::arg("ub"),
      "argmin 1/2 u^T H u - g^T u s.t. lb <= u <= ub (H positive definite); True if a bound is active");
  m.def("log3", [](const Array& R) { return array_of(walker::log3(mat3(R, "R"))); });
  m.def("exp3", [](const Array& w) { return array_of(walker::exp3(vec3(w, "w"))); });

  py::class_<walker::NativeIK>(m, "IK")
      .def(py::init([](const walker::Model& model, const py::dict& maps) {
             return walker::NativeIK(model, make_maps(maps));
           }),
           py::arg("model"), py::arg("maps"))
      .def(
          "integrate",
          [](const walker::NativeIK& ik, const Array& q, const Array& v) {
            need(q, {ik.model().nq}, "q");
            need(v, {ik.model().nv}, "v");
            Array out(ik.model().nq);
            ik.integrate(q.data(), v.data(), out.mutable_data());
            return out;
          },
          py::arg("q"), py::arg("v"), "Pinocchio's integrate(model, q, v)")
      .def(
          "difference",
          [](const walker::NativeIK& ik, const Array& q0, const Array& q1) {
            need(q0, {ik.model().nq}, "q0");
            need(q1, {ik.model().nq}, "q1");
            Array out(ik.model().nv);
            ik.difference(q0.data(), q1.data(), out.mutable_data());
            return out;
          },
          py::arg("q0"), py::arg("q1"), "Pinocchio's difference(model, q0, q1)")
      .def(
          "solve",
          [](walker::NativeIK& ik, py::handle q, const py::list& history, py::handle com, py::handle left,
             py::handle right, py::handle R_torso, int iterations, bool extrapolate) {
            // the arguments read in place where they are float64 arrays (Doubles: no copies, no conversions)
            using walker::arrays::Doubles;
            const int nq = ik.model().nq;
            auto config = [&](py::handle h, const char* name) {
              const Doubles a(h, true);
              if (a.ndim() != 1 || a.shape(0) != nq) need(a.array(), {nq}, name);
              return vec<double>(a);
            };
            auto point = [](const Doubles& a, const char* name) {
              if (a.ndim() != 1 || a.shape(0) != 3) need(a.array(), {3}, name);
              return Vec3{a.at(0), a.at(1), a.at(2)};
            };
            auto rotation = [](const Doubles& a, const char* name) {
              if (a.ndim() != 2 || a.shape(0) != 3 || a.shape(1) != 3) need(a.array(), {3, 3}, name);
              Mat3 R;
              for (int i = 0; i < 3; ++i)
                for (int j = 0; j < 3; ++j) R.m[i][j] = a.at(i, j);
              return R;
            };
            // a sole's 4 x 4 placement (pin.SE3.homogeneous): its rotation and translation
            auto placement = [](py::handle h, Mat3& R, Vec3& p, const char* name) {
              const Doubles a(h, false);
              if (a.ndim() != 2 || a.shape(0) != 4 || a.shape(1) != 4) need(a.array(), {4, 4}, name);
              for (int i = 0; i < 3; ++i) {
                for (int j = 0; j < 3; ++j) R.m[i][j] = a.at(i, j);
                p[i] = a.at(i, 3);
              }
            };
            const std::vector<double> q0 = config(q, "q");
            std::vector<std::vector<double>> hist;
            for (py::handle h : history) hist.push_back(config(h, "history entry"));
            walker::IKGoal goal;
            goal.com = point(Doubles(com, false), "com");
            placement(left, goal.R_left, goal.p_left, "left sole placement");
            placement(right, goal.R_right, goal.p_right, "right sole placement");
            goal.torso_free_yaw = R_torso.is_none();
            if (!goal.torso_free_yaw) goal.R_torso = rotation(Doubles(R_torso, false), "torso rotation");
            if (iterations < 0) throw py::value_error("iterations must be >= 0");
            walker::IKOutcome out;
            {
              py::gil_scoped_release release;
              out = ik.solve(q0, hist, goal, iterations, extrapolate);
            }
            // the warm start and the result's own copy of it, the joint targets, the task and posture errors
            Array q_out(nq), q_result(nq), joints(nq - 7), e(18), e_p(ik.n_posture());
            std::copy(out.q.begin(), out.q.end(), q_out.mutable_data());
            std::copy(out.q.begin(), out.q.end(), q_result.mutable_data());
            std::copy(out.q.begin() + 7, out.q.end(), joints.mutable_data());
            std::copy(out.e, out.e + 18, e.mutable_data());
            ik.posture_errors(out.q.data(), e_p.mutable_data());
            return py::make_tuple(q_out, q_result, joints, e, e_p, out.taken, out.constrained, out.converged);
          },
          py::arg("q"), py::arg("history"), py::arg("com"), py::arg("left_sole"), py::arg("right_sole"),
          py::arg("R_torso"), py::arg("iterations"), py::arg("extrapolate"),
          "WholeBodyIK.solve from the warm start q (history: the last converged solutions, at most two), the soles "
          "as 4 x 4 placements, R_torso None for upright with the yaw free: (q, a copy of q, its joints, the 18 "
          "task errors, the posture errors, iterations, constrained iterations, converged)")
      .def(
          "ground_static_forces",
          [](const walker::NativeIK& ik, py::handle gravity_vector, int fid_l, int fid_r, int support, py::handle zmp,
             py::handle com, double gravity, double com_height, double mass) {
            using walker::arrays::Doubles;
            const walker::Model& model = ik.model();
            if (support < 0 || support > 2) throw py::value_error("support must be 0 (double), 1 (left) or 2 (right)");
            const Doubles g(gravity_vector, false), z(zmp, false), c(com, false);
            if (g.ndim() != 1 || g.shape(0) != 3) need(g.array(), {3}, "gravity");
            if (z.ndim() != 1 || z.shape(0) < 2) need(z.array(), {2}, "zmp");
            if (c.ndim() != 1 || c.shape(0) < 2) need(c.array(), {2}, "com");
            Array tau(model.nv);
            walker::servo::lipm_static_forces(ik, {g.at(0), g.at(1), g.at(2)}, fid_l, fid_r, support, z.at(0), z.at(1),
                                              c.at(0), c.at(1), gravity, com_height, mass, tau.mutable_data());
            return tau;
          },
          py::arg("gravity_vector"), py::arg("fid_l"), py::arg("fid_r"), py::arg("support"), py::arg("zmp"),
          py::arg("com"), py::arg("gravity"), py::arg("com_height"), py::arg("mass"),
          "static_forces with the LIPM's ground force (mass, gravity, com_height; CoM com and ZMP zmp, their first "
          "two entries) at the ZMP on the loaded soles (walker.control.compliance)");

  bind_estimator(m);
  bind_lipm(m);
  bind_feet(m);
  bind_servo(m);
}
