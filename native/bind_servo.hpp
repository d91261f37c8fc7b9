// pybind11 binding of the servo targets (servo.hpp): walker/control/servo_targets.py calls it with kernels =
// "native", on the native IK's kinematics of its solution. Self-contained: module.cpp calls bind_servo(m) once.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "arrays.hpp"
#include "ik.hpp"
#include "servo.hpp"

inline void bind_servo(pybind11::module_& m) {
  namespace py = pybind11;
  using walker::arrays::Array;
  using walker::arrays::Doubles;
  using walker::arrays::need;
  using walker::servo::Targets;
  using Pairs = std::vector<std::pair<int, int>>;
  auto make = [](const std::vector<double>& lag_gain, double dt, const std::vector<double>& inv_kp, const Pairs& pairs,
                 double share, const std::vector<double>& gravity_vector, int fid_l, int fid_r, double gravity,
                 double com_height, double mass) {
    const auto n = inv_kp.size();
    if (!lag_gain.empty() && lag_gain.size() != n)
      throw py::value_error("lag_gain must have one entry per joint (" + std::to_string(n) + "), got " +
                            std::to_string(lag_gain.size()));
    if (gravity_vector.size() != 3) throw py::value_error("gravity_vector must have 3 entries");
    if (!(dt > 0.0)) throw py::value_error("dt must be > 0 s");
    for (const auto& [a, b] : pairs)
      if (a < 0 || b < 0 || a >= static_cast<int>(n) || b >= static_cast<int>(n))
        throw py::value_error("coupled joint indices must lie in [0, " + std::to_string(n) + ")");
    Targets s;
    s.lag_gain = lag_gain;
    s.dt = dt;
    s.inv_kp = inv_kp;
    s.pairs = pairs;
    s.share = share;
    s.gravity_vector = {gravity_vector[0], gravity_vector[1], gravity_vector[2]};
    s.fid_l = fid_l;
    s.fid_r = fid_r;
    s.gravity = gravity;
    s.com_height = com_height;
    s.mass = mass;
    return s;
  };
  py::class_<Targets>(m, "ServoTargets", "The servo targets from the IK's joint targets (native/servo.hpp)")
      .def(py::init([make](const std::vector<double>& lag_gain, double dt, const std::vector<double>& inv_kp,
                           const Pairs& pairs, double share, const std::vector<double>& gravity_vector, int fid_l,
                           int fid_r, double gravity, double com_height, double mass) {
             return make(lag_gain, dt, inv_kp, pairs, share, gravity_vector, fid_l, fid_r, gravity, com_height, mass);
           }),
           py::arg("lag_gain"), py::arg("dt"), py::arg("inv_kp"), py::arg("pairs"), py::arg("share"),
           py::arg("gravity_vector"), py::arg("fid_l"), py::arg("fid_r"), py::arg("gravity"), py::arg("com_height"),
           py::arg("mass"), "lag_gain: empty for no velocity feedforward")
      .def(py::pickle(  // constants only: a copy (deepcopy, pickle) of a controller takes them along
          [](const Targets& s) {
            const std::vector<double> g(s.gravity_vector.begin(), s.gravity_vector.end());
            return py::make_tuple(s.lag_gain, s.dt, s.inv_kp, s.pairs, s.share, g, s.fid_l, s.fid_r, s.gravity,
                                  s.com_height, s.mass);
          },
          [make](const py::tuple& t) {
            if (t.size() != 11) throw py::value_error("not a ServoTargets state");
            return make(t[0].cast<std::vector<double>>(), t[1].cast<double>(), t[2].cast<std::vector<double>>(),
                        t[3].cast<Pairs>(), t[4].cast<double>(), t[5].cast<std::vector<double>>(), t[6].cast<int>(),
                        t[7].cast<int>(), t[8].cast<double>(), t[9].cast<double>(), t[10].cast<double>());
          }))
      .def(
          "targets",
          [](const Targets& s, const walker::NativeIK& ik, py::handle q_ik, py::handle previous, int support,
             py::handle zmp, py::handle com) {
            if (support < 0 || support > 2) throw py::value_error("support must be 0 (double), 1 (left) or 2 (right)");
            const py::ssize_t n = s.joints();
            const Doubles q(q_ik, true), z(zmp, false), c(com, false);
            if (q.ndim() != 1 || q.shape(0) != n) need(q.array(), {n}, "q_ik");
            if (z.ndim() != 1 || z.shape(0) < 2) need(z.array(), {2}, "zmp");
            if (c.ndim() != 1 || c.shape(0) < 2) need(c.array(), {2}, "com");
            const double* prev = nullptr;
            std::optional<Doubles> p;
            if (!previous.is_none()) {
              p.emplace(previous, true);
              if (p->ndim() != 1 || p->shape(0) != n) need(p->array(), {n}, "previous");
              prev = p->data();
            }
            Array out(n);
            try {
              s.compute(ik, q.data(), prev, support, z.at(0), z.at(1), c.at(0), c.at(1), out.mutable_data());
            } catch (const std::invalid_argument& e) {
              throw py::value_error(e.what());
            }
            return out;
          },
          py::arg("ik"), py::arg("q_ik"), py::arg("previous"), py::arg("support"), py::arg("zmp"), py::arg("com"),
          "q_ik + lag_gain (q_ik - previous) / dt (previous None: no such term) + share tau / kp, tau the joint "
          "torques holding the IK kernel's solution against gravity and the LIPM ground force at zmp (support 0 "
          "double, 1 left, 2 right; the first two entries of zmp and com)");
}
