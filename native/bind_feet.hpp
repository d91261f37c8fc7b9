// pybind11 bindings of the foot-mass terms (feet.hpp): FeetTerms fills the walking controller's samples, D and S
// arrays in place (WalkingController._ensure_terms) along the plan it was last given, whose footsteps it reads from
// the FootstepPlan itself (no Python loop; a plan change reads the footsteps it moved, not those it kept; 19
// footsteps about 4 us, the ~110 frames a change refills about 6 us). Where the Python path
// raises (a plan whose sides do not alternate, no footstep of one side yet) it calls the Python path to raise
// the same error (walker/control/foot_masses.py builds it). Picklable, so a copied controller keeps its terms.
// Self-contained: module.cpp includes it before its own helpers and calls bind_feet(m) once.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "arrays.hpp"
#include "feet.hpp"

namespace walker::feet_bindings {

namespace py = pybind11;

// The attribute names read from a plan, interned once (kept for the process: no destruction after Python's).
struct Names {
  py::str steps{"steps"}, side{"side"}, x{"x"}, y{"y"}, t_begin{"t_begin"}, double_support{"double_support"},
      t_end{"t_end"};
};

inline const Names& names() {
  static const Names* n = new Names();
  return *n;
}

inline py::object attribute(PyObject* obj, const py::str& name) {
  PyObject* v = PyObject_GetAttr(obj, name.ptr());
  if (v == nullptr) throw py::error_already_set();
  return py::reinterpret_steal<py::object>(v);
}

inline double number(PyObject* obj, const py::str& name) {
  const py::object v = attribute(obj, name);
  const double d = PyFloat_AsDouble(v.ptr());
  if (d == -1.0 && PyErr_Occurred()) throw py::error_already_set();
  return d;
}

// The footsteps of a FootstepPlan (its `steps`, held in `held` as a list or tuple): sides, positions and support
// times. A footstep object that is also footstep i of the previous plan (`previous`, held in `previous_held`,
// read into `previous_plan`) is not read again: footsteps are immutable, and a plan change (a lunge, a landing)
// moves the footsteps from one index on and keeps the objects before it.
inline feet::Plan plan_of(const py::object& plan, py::object& held, const py::object& previous_held,
                          const feet::Plan& previous_plan) {
  const Names& a = names();
  const py::object steps = attribute(plan.ptr(), a.steps);
  PyObject* seq = PySequence_Fast(steps.ptr(), "the plan's steps must be a sequence");
  if (seq == nullptr) throw py::error_already_set();
  held = py::reinterpret_steal<py::object>(seq);
  const Py_ssize_t n = PySequence_Fast_GET_SIZE(seq);
  PyObject** items = PySequence_Fast_ITEMS(seq);
  Py_ssize_t n_old = 0;
  PyObject** old = nullptr;
  if (previous_held && !previous_held.is_none()) {
    n_old = std::min(PySequence_Fast_GET_SIZE(previous_held.ptr()), static_cast<Py_ssize_t>(previous_plan.steps.size()));
    old = PySequence_Fast_ITEMS(previous_held.ptr());
  }
  feet::Plan out;
  out.steps.resize(static_cast<size_t>(n));
  for (Py_ssize_t i = 0; i < n; ++i) {
    PyObject* f = items[i];
    feet::Step& s = out.steps[static_cast<size_t>(i)];
    if (i < n_old && old[i] == f) {
      s = previous_plan.steps[static_cast<size_t>(i)];
      continue;
    }
    const py::object side = attribute(f, a.side);
    if (PyUnicode_Check(side.ptr()) && PyUnicode_CompareWithASCIIString(side.ptr(), "left") == 0)
      s.side = feet::kLeft;
    else if (PyUnicode_Check(side.ptr()) && PyUnicode_CompareWithASCIIString(side.ptr(), "right") == 0)
      s.side = feet::kRight;
    else
      throw py::value_error("footstep " + std::to_string(i) + ": side must be 'left' or 'right', got " +
                            std::string(py::repr(side)));
    s.x = number(f, a.x);
    s.y = number(f, a.y);
    s.t_begin = number(f, a.t_begin);
    s.t_single = s.t_begin + number(f, a.double_support);  // Footstep.t_single
    s.t_end = number(f, a.t_end);
  }
  out.finish();
  return out;
}

using arrays::written;

class FeetTerms {
 public:
  FeetTerms(const py::array& samples, const py::array& D, const py::array& S, double t0, double dt, double height,
            double mass, double foot_mass, double mass_height, double gravity, py::object on_error)
      : samples_(written(samples, {-1, 2, 3}, "samples")),
        D_(written(D, {samples.shape(0)}, "D")),
        S_(written(S, {samples.shape(0), 2}, "S")),
        n_(static_cast<long>(samples.shape(0))),
        t0_(t0),
        height_(height),
        on_error_(std::move(on_error)) {
    m_.dt = dt;
    m_.mass = mass;
    m_.foot_mass = foot_mass;
    m_.mass_height = mass_height;
    m_.gravity = gravity;
    ps_ = static_cast<double*>(samples_.mutable_data());
    pD_ = static_cast<double*>(D_.mutable_data());
    pS_ = static_cast<double*>(S_.mutable_data());
  }

  void set_plan(const py::object& plan) {
    py::object held;
    feet::Plan p = plan_of(plan, held, steps_, fplan_);  // first: a plan it cannot read leaves the old one
    fplan_ = std::move(p);
    steps_ = std::move(held);
    plan_ = plan;
  }

  std::pair<long, long> fill(long upto, long valid, long sampled) {
    if (plan_.is_none()) throw py::value_error("FeetTerms.fill: no plan (set_plan first)");
    if (valid < 0 || valid > n_ || sampled < 0 || sampled > n_)
      throw py::value_error("FeetTerms.fill: valid = " + std::to_string(valid) + ", sampled = " +
                            std::to_string(sampled) + "; valid range is [0, " + std::to_string(n_) + "]");
    upto = std::min(upto, n_);
    if (upto <= valid) return {valid, sampled};
    const feet::FillResult r = feet::fill(fplan_, height_, t0_, m_, n_, upto, valid, sampled, ps_, pD_, pS_);
    if (r.failed >= 0) python_error(t0_ + static_cast<double>(r.failed) * m_.dt);
    if (r.zero_division) {
      PyErr_SetString(PyExc_ZeroDivisionError, "float division by zero");
      throw py::error_already_set();
    }
    return {r.valid, r.sampled};
  }

  py::tuple positions(double t) {
    if (plan_.is_none()) throw py::value_error("FeetTerms.positions: no plan (set_plan first)");
    double p[6];
    if (!feet::positions(fplan_, height_, t, p)) python_error(t);
    return py::make_tuple(py::make_tuple(p[0], p[1], p[2]), py::make_tuple(p[3], p[4], p[5]));
  }

  py::tuple state() const {
    return py::make_tuple(samples_, D_, S_, t0_, m_.dt, height_, m_.mass, m_.foot_mass, m_.mass_height, m_.gravity,
                          on_error_, plan_);
  }

 private:
  // the Python path's error for the sample at t (on_error(plan, height, t) raises it)
  [[noreturn]] void python_error(double t) {
    on_error_(plan_, height_, t);
    throw std::logic_error("FeetTerms: the native sampler refused t = " + std::to_string(t) +
                           " but the Python path raised nothing there");
  }

  py::array samples_, D_, S_;
  double *ps_ = nullptr, *pD_ = nullptr, *pS_ = nullptr;
  long n_;
  double t0_, height_;
  feet::Masses m_;
  py::object on_error_;
  py::object plan_ = py::none();
  py::object steps_ = py::none();  // plan_'s footsteps as a list or tuple (their objects stay alive with it)
  feet::Plan fplan_;
};

}  // namespace walker::feet_bindings

inline void bind_feet(pybind11::module_& m) {
  namespace py = pybind11;
  using walker::feet_bindings::FeetTerms;

  py::class_<FeetTerms>(m, "FeetTerms")
      .def(py::init<const py::array&, const py::array&, const py::array&, double, double, double, double, double,
                    double, double, py::object>(),
           py::arg("samples"), py::arg("D"), py::arg("S"), py::arg("t0"), py::arg("dt"), py::arg("height"),
           py::arg("mass"), py::arg("foot_mass"), py::arg("mass_height"), py::arg("gravity"), py::arg("on_error"),
           "fills samples (n, 2, 3), D (n,) and S (n, 2) in place; on_error(plan, height, t) raises the Python "
           "path's error for a sample it cannot take")
      .def("set_plan", &FeetTerms::set_plan, py::arg("plan"), "the plan to sample from now on (its footsteps)")
      .def("fill", &FeetTerms::fill, py::arg("upto"), py::arg("valid"), py::arg("sampled"),
           "make the frames < upto valid, from `valid` frames with terms and `sampled` with samples; returns the "
           "new (valid, sampled)")
      .def("positions", &FeetTerms::positions, py::arg("t"),
           "((left x, y, z), (right x, y, z)) sole positions at t (FeetPositions.positions)")
      .def(py::pickle([](const FeetTerms& k) { return k.state(); },
                      [](const py::tuple& s) {
                        if (s.size() != 12) throw py::value_error("FeetTerms state: 12 entries");
                        FeetTerms k(s[0].cast<py::array>(), s[1].cast<py::array>(), s[2].cast<py::array>(),
                                    s[3].cast<double>(), s[4].cast<double>(), s[5].cast<double>(),
                                    s[6].cast<double>(), s[7].cast<double>(), s[8].cast<double>(),
                                    s[9].cast<double>(), s[10]);
                        if (!s[11].is_none()) k.set_plan(s[11]);
                        return k;
                      }));
}
