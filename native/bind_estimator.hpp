// pybind11 bindings of the estimator's kernels (estimator.hpp): the orientation filter and the floating-base
// reconstruction on their own (the tests hold them to the Python classes), and the state estimator's tick in one
// call, update (begin and finish of estimator.hpp, with the support sole's lookup by side between them).
// walker/estimation/estimator.py builds them and turns their results into an Estimate. Self-contained: module.cpp includes it before its own
// helpers and calls bind_estimator(m) once.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <optional>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "estimator.hpp"

namespace walker::estimator_bindings {

namespace py = pybind11;

using arrays::Array;
using arrays::array_of;
using arrays::IntArray;
using arrays::vec3;

// The Python type of EstimatorInputError (created once with the module; its args are (code, values)).
inline PyObject*& input_error_type() {
  static PyObject* type = nullptr;
  return type;
}

inline Values values(const Array& a) { return Values{a.data(), static_cast<long>(a.size()), a.ndim() == 1}; }

using arrays::Doubles;

inline Values values(const Doubles& d) { return Values{d.data(), static_cast<long>(d.size()), d.ndim() == 1}; }

// 4 x 4 homogeneous matrix of a placement (pin.SE3.homogeneous)
inline Array homogeneous(const SE3& M) {
  Array out({4, 4});
  double* d = out.mutable_data();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) d[4 * i + j] = M.R.m[i][j];
    d[4 * i + 3] = M.p[i];
  }
  d[12] = d[13] = d[14] = 0.0;
  d[15] = 1.0;
  return out;
}

inline Array points_array(const std::vector<Vec3>& pts) {
  Array out({static_cast<py::ssize_t>(pts.size()), py::ssize_t{3}});
  double* d = out.mutable_data();
  for (size_t i = 0; i < pts.size(); ++i) std::copy(pts[i].begin(), pts[i].end(), d + 3 * i);
  return out;
}

inline const char* side_name(int s) { return s == kLeft ? "left" : "right"; }

// "left" / "right" as interned Python strings, made once with the module (a tick hands one out and looks one up;
// interned, they compare by identity with the literals of the Python code)
inline PyObject*& side_object(int s) {
  static PyObject* names[2] = {nullptr, nullptr};
  return names[s == kLeft ? 0 : 1];
}
inline py::object side_str(int s) { return py::reinterpret_borrow<py::object>(side_object(s)); }

inline int side_index(const std::string& s) {
  if (s == "left") return kLeft;
  if (s == "right") return kRight;
  throw py::value_error("side must be 'left' or 'right'");
}

// rigid: a list of (side, rows, offsets (n, 3)); loose: rows and frame ids.
inline BaseLayout make_layout(int imu, int left_sole, int right_sole, int n_points, const py::list& rigid,
                              const std::vector<int>& loose_rows, const std::vector<int>& loose_frames) {
  BaseLayout L;
  L.imu = imu;
  L.soles = {left_sole, right_sole};
  L.n_points = n_points;
  for (const py::handle& item : rigid) {
    const py::tuple g = item.cast<py::tuple>();
    if (g.size() != 3) throw py::value_error("rigid points: (side, rows, offsets) per group");
    SolePoints sp;
    sp.side = side_index(g[0].cast<std::string>());
    sp.rows = g[1].cast<std::vector<int>>();
    const Array offsets = g[2].cast<Array>();
    if (offsets.ndim() != 2 || offsets.shape(1) != 3 || offsets.shape(0) != static_cast<py::ssize_t>(sp.rows.size()))
      throw py::value_error("rigid points: offsets must have shape (len(rows), 3)");
    for (size_t i = 0; i < sp.rows.size(); ++i) {
      const double* o = offsets.data() + 3 * i;
      sp.offsets.push_back({o[0], o[1], o[2]});
    }
    L.rigid.push_back(std::move(sp));
  }
  L.loose_rows = loose_rows;
  L.loose_frames = loose_frames;
  return L;
}

// finish's results as a tuple: (support, changed, R_world_base, p_world_base, com, joints, left sole (4, 4),
// right sole (4, 4), com_velocity, com_odometry, force_left, force_right, cop_left | None, cop_right | None,
// zmp (2,) | None).
inline py::tuple result_tuple(const EstimateResult& r) {
  Array joints(static_cast<py::ssize_t>(r.joints.size()));
  std::copy(r.joints.begin(), r.joints.end(), joints.mutable_data());
  auto cop = [&](int s) -> py::object {
    if (!r.has_cop[s]) return py::none();
    return array_of(r.cop[s]);
  };
  py::object zmp = py::none();
  if (r.has_zmp) {
    Array z(2);
    z.mutable_data()[0] = r.zmp[0];
    z.mutable_data()[1] = r.zmp[1];
    zmp = z;
  }
  return py::make_tuple(side_str(r.support), r.changed, array_of(r.base.R), array_of(r.base.p),
                        array_of(r.base.com), joints, homogeneous(r.base.soles[0]), homogeneous(r.base.soles[1]),
                        array_of(r.com_velocity), array_of(r.com_odometry), r.force[0], r.force[1], cop(0), cop(1),
                        zmp);
}

// The support sole's position given to a tick: nullptr for None; `shape_ok` false if it is not (x, y, z).
inline const double* support_position(const py::object& p, std::optional<Doubles>& held, bool& shape_ok) {
  if (p.is_none()) return nullptr;
  held.emplace(p, true);
  shape_ok = held->ndim() == 1 && held->size() == 3;
  return held->data();
}

// The state as Python values, in the Python objects' own forms: (orientation q (w, x, y, z) | None, its t, its
// rate, its n; support | None; velocity t | None, last x | None, velocity | None; anchors left, right; odometry
// left, right; offset sum [3 floats], offset count).
inline py::tuple state_tuple(const EstimatorState& s) {
  const OrientationState& o = s.orientation;
  py::object q = py::none();
  if (o.started) q = py::make_tuple(o.q[0], o.q[1], o.q[2], o.q[3]);
  py::object support = py::none();
  if (s.support != kNoSide) support = side_str(s.support);
  py::object vt = py::none(), vx = py::none(), vv = py::none();
  if (s.velocity_started) {
    vt = py::float_(s.velocity_t);
    vx = array_of(s.velocity_x);
    vv = array_of(s.velocity);
  }
  py::list offset_sum;
  for (double v : s.offset_sum) offset_sum.append(v);
  return py::make_tuple(q, o.t, py::make_tuple(o.rate[0], o.rate[1], o.rate[2]), o.n, support, vt, vx, vv,
                        array_of(s.anchors[0]), array_of(s.anchors[1]), array_of(s.odometry[0]),
                        array_of(s.odometry[1]), offset_sum, s.offset_n);
}

inline EstimatorState state_from(const py::tuple& t) {
  if (t.size() != 14) throw py::value_error("estimator state: 14 entries");
  EstimatorState s;
  OrientationState& o = s.orientation;
  o.started = !t[0].is_none();
  if (o.started) {
    const auto q = t[0].cast<std::vector<double>>();
    if (q.size() != 4) throw py::value_error("estimator state: the orientation needs 4 entries");
    o.q = {q[0], q[1], q[2], q[3]};
  }
  o.t = t[1].cast<double>();
  const auto rate = t[2].cast<std::vector<double>>();
  if (rate.size() != 3) throw py::value_error("estimator state: the rate needs 3 entries");
  o.rate = {rate[0], rate[1], rate[2]};
  o.n = t[3].cast<long>();
  s.support = t[4].is_none() ? kNoSide : side_index(t[4].cast<std::string>());
  s.velocity_started = !t[5].is_none();
  if (s.velocity_started) {
    s.velocity_t = t[5].cast<double>();
    s.velocity_x = vec3(t[6].cast<Array>(), "velocity filter sample");
    s.velocity = vec3(t[7].cast<Array>(), "velocity");
  }
  s.anchors = {vec3(t[8].cast<Array>(), "left anchor"), vec3(t[9].cast<Array>(), "right anchor")};
  s.odometry = {vec3(t[10].cast<Array>(), "left odometry"), vec3(t[11].cast<Array>(), "right odometry")};
  const auto sum = t[12].cast<std::vector<double>>();
  if (sum.size() != 3) throw py::value_error("estimator state: the offset sum needs 3 entries");
  s.offset_sum = {sum[0], sum[1], sum[2]};
  s.offset_n = t[13].cast<long>();
  return s;
}

}  // namespace walker::estimator_bindings

inline void bind_estimator(pybind11::module_& m) {
  namespace py = pybind11;
  using namespace walker::estimator_bindings;
  using walker::EstimatorInputError;
  using walker::FloatingBase;
  using walker::StateEstimator;

  PyObject* type = PyErr_NewException("walker._native.EstimatorInputError", PyExc_ValueError, nullptr);
  if (type == nullptr) throw py::error_already_set();
  input_error_type() = type;  // held for the module's lifetime
  for (int s : {walker::kLeft, walker::kRight}) {
    side_object(s) = PyUnicode_InternFromString(side_name(s));  // held for the module's lifetime
    if (side_object(s) == nullptr) throw py::error_already_set();
  }
  m.attr("EstimatorInputError") = py::handle(type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const EstimatorInputError& e) {
      const py::tuple args = py::make_tuple(e.code, py::tuple(py::cast(e.values)));
      PyErr_SetObject(input_error_type(), args.ptr());
    }
  });

  py::class_<walker::OrientationFilter>(m, "OrientationFilter")
      .def(py::init<double>(), py::arg("time_constant"))
      .def_property_readonly("tau", &walker::OrientationFilter::tau)
      .def(
          "update",
          [](walker::OrientationFilter& f, double t, const Array& quat, const Array& gyro) {
            const walker::Quat q = f.update(t, values(quat), values(gyro));
            Array out(4);
            std::copy(q.begin(), q.end(), out.mutable_data());
            return out;
          },
          py::arg("t"), py::arg("quat"), py::arg("gyro"),
          "the filtered orientation (w, x, y, z) (OrientationFilter.update)");

  py::class_<FloatingBase>(m, "FloatingBase")
      .def(py::init([](const walker::Model& model, int imu, int left_sole, int right_sole, int n_points,
                       const py::list& rigid, const std::vector<int>& loose_rows,
                       const std::vector<int>& loose_frames) {
             return FloatingBase(model, make_layout(imu, left_sole, right_sole, n_points, rigid, loose_rows,
                                                    loose_frames));
           }),
           py::arg("model"), py::arg("imu"), py::arg("left_sole"), py::arg("right_sole"), py::arg("n_points"),
           py::arg("rigid"), py::arg("loose_rows"), py::arg("loose_frames"))
      .def(
          "update",
          [](FloatingBase& b, const Array& joints, const Array& quat, const std::string& support,
             const Array& p_sole) {
            if (joints.ndim() != 1 || joints.size() != b.n_joints())
              throw py::value_error("joints must have shape (" + std::to_string(b.n_joints()) + ",)");
            const walker::Values q = values(quat);
            if (!q.is(4)) throw py::value_error("quaternion must have shape (4,)");
            const walker::Mat3 R = walker::quat_rotation(walker::Quat{q.data[0], q.data[1], q.data[2], q.data[3]});
            b.set_joints(joints.data());
            const walker::BaseReconstruction r = b.reconstruct(R, side_index(support), vec3(p_sole, "p_sole"));
            return py::make_tuple(array_of(r.R), array_of(r.p), array_of(r.com), homogeneous(r.soles[0]),
                                  homogeneous(r.soles[1]), points_array(r.points));
          },
          py::arg("joints"), py::arg("quat"), py::arg("support"), py::arg("p_sole"),
          "(R_world_base, p_world_base, com, left sole (4, 4), right sole (4, 4), points (n, 3)) "
          "(FloatingBaseEstimator.update)");

  py::class_<StateEstimator>(m, "StateEstimator")
      .def(py::init([](const FloatingBase& base, double min_contact_force, double hysteresis, double velocity_tau,
                       double ground_height, double odometry_min_share, double orientation_tau, int fsr_per_foot) {
             walker::EstimatorSettings s;
             s.min_contact_force = min_contact_force;
             s.hysteresis = hysteresis;
             s.velocity_tau = velocity_tau;
             s.ground_height = ground_height;
             s.odometry_min_share = odometry_min_share;
             s.orientation_tau = orientation_tau;
             s.fsr_per_foot = fsr_per_foot;
             return StateEstimator(base, s);
           }),
           py::arg("base"), py::arg("min_contact_force"), py::arg("hysteresis"), py::arg("velocity_tau"),
           py::arg("ground_height"), py::arg("odometry_min_share"), py::arg("orientation_tau"),
           py::arg("fsr_per_foot"))
      .def(
          "set_joint_order",
          [](StateEstimator& e, const IntArray& take, long n_record) {
            e.set_joint_order(std::vector<int>(take.data(), take.data() + take.size()), n_record);
          },
          py::arg("take"), py::arg("n_record"), "robot joint i is record entry take[i] of n_record")
      .def(
          "update",
          [](StateEstimator& e, double t, py::handle q, py::handle quat, py::handle gyro, py::handle fl,
             py::handle fr, const py::object& p_support, const py::object& soles) {
            const Doubles q_(q, true), quat_(quat, true), gyro_(gyro, true), fl_(fl, true), fr_(fr, true);
            const int side = e.begin(t, values(q_), values(quat_), values(gyro_), values(fl_), values(fr_));
            py::object p = p_support;
            // the support sole's position looked up by side: a lookup that raises leaves the state as it was
            // (begin works on a copy)
            if (p.is_none() && !soles.is_none()) p = soles[side_str(side)];
            std::optional<Doubles> held;
            bool shape_ok = true;
            const double* ps = support_position(p, held, shape_ok);
            return result_tuple(e.finish(ps, shape_ok));
          },
          py::arg("t"), py::arg("q"), py::arg("quat"), py::arg("gyro"), py::arg("fsr_left"), py::arg("fsr_right"),
          py::arg("p_support"), py::arg("soles"),
          "a whole tick, the support sole at p_support, else at soles[support side] (a mapping), else at its "
          "anchor (both None); the result tuple of result_tuple")
      .def("state", [](const StateEstimator& e) { return state_tuple(e.state()); })
      .def(
          "set_state", [](StateEstimator& e, const py::tuple& t) { e.set_state(state_from(t)); }, py::arg("state"))
      .def(
          "set_anchor",
          [](StateEstimator& e, const std::string& side, const Array& p) {
            e.set_anchor(side_index(side), vec3(p, "sole position"));
          },
          py::arg("side"), py::arg("p"));
}
