// pybind11 bindings of the LIPM pattern's tick (lipm.hpp): the delayed observer's correct / advance and the
// preview law over the LIPM body's reference window. walker/control/delayed_observer.py and
// walker/control/walking_controller.py call them with kernels = "native". Self-contained: module.cpp calls
// bind_lipm(m) once. The per-tick arguments are read in place (arrays::Doubles), the buffers the observer
// shifts written in place.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <string>
#include <vector>

#include "arrays.hpp"
#include "lipm.hpp"

namespace walker::lipm_bindings {

namespace py = pybind11;

using arrays::Array;
using arrays::need;

// A buffer the kernel writes into: float64, C-contiguous, writeable (no silent copy), of shape (rows, cols).
using Buffer = py::array_t<double, py::array::c_style>;

inline double* buffer(Buffer& a, py::ssize_t rows, py::ssize_t cols, const char* name) {
  return static_cast<double*>(arrays::written(a, {rows, cols}, name).mutable_data());
}

inline void copy_to(const Array& a, double* out, std::initializer_list<py::ssize_t> shape, const char* name) {
  need(a, shape, name);
  std::copy(a.data(), a.data() + a.size(), out);
}

}  // namespace walker::lipm_bindings

inline void bind_lipm(pybind11::module_& m) {
  namespace py = pybind11;
  namespace lipm = walker::lipm;
  using walker::arrays::Array;
  using walker::arrays::Doubles;
  using walker::arrays::need;
  using walker::lipm_bindings::Buffer;
  using walker::lipm_bindings::buffer;
  using walker::lipm_bindings::copy_to;
  py::class_<lipm::Observer>(m, "LipmObserver", "The delayed observer's tick (native/lipm.hpp)")
      .def(py::init([](const Array& A0, const Array& A_pred, const Array& L, double dt) {
             lipm::Observer o;
             copy_to(A0, o.A0, {3, 3}, "A0");
             copy_to(A_pred, o.A_pred, {3, 3}, "A_pred");
             copy_to(L, o.L, {3, 2}, "L");
             o.dt = dt;
             return o;
           }),
           py::arg("A0"), py::arg("A_pred"), py::arg("L"), py::arg("dt"))
      .def(py::pickle(  // constants only: a copy (deepcopy, pickle) of an observer takes them along
          [](const lipm::Observer& o) {
            return py::make_tuple(std::vector<double>(o.A0, o.A0 + 9), std::vector<double>(o.A_pred, o.A_pred + 9),
                                  std::vector<double>(o.L, o.L + 6), o.dt);
          },
          [](const py::tuple& t) {
            if (t.size() != 4) throw py::value_error("not a LipmObserver state");
            lipm::Observer o;
            const auto A0 = t[0].cast<std::vector<double>>(), Ap = t[1].cast<std::vector<double>>(),
                       L = t[2].cast<std::vector<double>>();
            if (A0.size() != 9 || Ap.size() != 9 || L.size() != 6)
              throw py::value_error("not a LipmObserver state");
            std::copy(A0.begin(), A0.end(), o.A0);
            std::copy(Ap.begin(), Ap.end(), o.A_pred);
            std::copy(L.begin(), L.end(), o.L);
            o.dt = t[3].cast<double>();
            return o;
          }))
      .def(
          "correct",
          [](const lipm::Observer& o, const py::object& delta_, const py::object& x_obs_, const py::object& dt_inputs_,
             bool now) {
            const Doubles delta(delta_, true), x_obs(x_obs_, true), dt_inputs(dt_inputs_, true);
            need(delta.array(), {2, -1}, "delta");
            const py::ssize_t P = delta.shape(1);
            need(x_obs.array(), {3, P}, "x_obs");
            need(dt_inputs.array(), {-1, P}, "dt_inputs");
            const int d = static_cast<int>(dt_inputs.shape(0));
            if (d < 1) throw py::value_error("dt_inputs must hold at least one input (delay >= 1)");
            Array e({py::ssize_t{3}, P}), x_next({py::ssize_t{3}, P}), x_hat({py::ssize_t{3}, P});
            py::object e_now = py::none();
            double* e_now_out = nullptr;
            if (now) {
              Array a({py::ssize_t{3}, P});
              e_now_out = a.mutable_data();
              e_now = a;
            }
            o.correct(delta.data(), x_obs.data(), dt_inputs.data(), d, static_cast<int>(P), e.mutable_data(),
                      x_next.mutable_data(), x_hat.mutable_data(), e_now_out);
            return py::make_tuple(e, x_next, x_hat, e_now);
          },
          py::arg("delta"), py::arg("x_obs"), py::arg("dt_inputs"), py::arg("now"),
          "(e, x_obs(k - d + 1), x_hat(k), e_now or None) for delta (2, P), x_obs (3, P), dt u of the last d inputs")
      .def(
          "correct_whole",
          [](const lipm::Observer& o, const py::object& com_, const py::object& zmp_, const py::object& feet_,
             const py::object& S_, const py::object& D_, long j, double m, double m_foot, double gravity,
             const py::object& x_obs_, const py::object& dt_inputs_, bool now) {
            const Doubles com(com_, true), zmp(zmp_, true), feet(feet_, true), S(S_, true), D(D_, true),
                x_obs(x_obs_, true), dt_inputs(dt_inputs_, true);
            if (com.ndim() != 1 || com.shape(0) < 2) need(com.array(), {2}, "com");
            if (zmp.ndim() != 1 || zmp.shape(0) < 2) need(zmp.array(), {2}, "zmp");
            const py::ssize_t n = D.shape(0);
            need(D.array(), {-1}, "D");
            need(feet.array(), {n, 2, 3}, "feet");
            need(S.array(), {n, 2}, "S");
            need(x_obs.array(), {3, 2}, "x_obs");
            need(dt_inputs.array(), {-1, 2}, "dt_inputs");
            if (j < 0 || j >= n) throw py::index_error("frame " + std::to_string(j) + " outside [0, " + std::to_string(n) + ")");
            const int d = static_cast<int>(dt_inputs.shape(0));
            if (d < 1) throw py::value_error("dt_inputs must hold at least one input (delay >= 1)");
            Array delta({2, 2});
            lipm::body_error(com.data(), zmp.data(), feet.data() + 6 * j, S.data() + 2 * j, D.data()[j], m, m_foot,
                             m - 2.0 * m_foot, gravity, x_obs.data(), delta.mutable_data());
            Array e({3, 2}), x_next({3, 2}), x_hat({3, 2});
            py::object e_now = py::none();
            double* e_now_out = nullptr;
            if (now) {
              Array a({3, 2});
              e_now_out = a.mutable_data();
              e_now = a;
            }
            o.correct(delta.data(), x_obs.data(), dt_inputs.data(), d, 2, e.mutable_data(), x_next.mutable_data(),
                      x_hat.mutable_data(), e_now_out);
            return py::make_tuple(delta, e, x_next, x_hat, e_now);
          },
          py::arg("com"), py::arg("zmp"), py::arg("feet"), py::arg("S"), py::arg("D"), py::arg("j"), py::arg("m"),
          py::arg("m_foot"), py::arg("gravity"), py::arg("x_obs"), py::arg("dt_inputs"), py::arg("now"),
          "(delta, then correct's four results) for the delta of whole-body measurements com, zmp (first two entries) of a body carrying point-"
          "mass feet (mass m, each foot m_foot): feet (n, 2, 3), S (n, 2), D (n,) the feet's positions and terms, "
          "row j the measurement's frame; two planes")
      .def(
          "advance",
          [](const lipm::Observer& o, const py::object& x_hat_, const py::object& u_, Buffer& inputs,
             Buffer& dt_inputs) {
            const Doubles x_hat(x_hat_, true), u(u_, true);
            need(x_hat.array(), {3, -1}, "x_hat");
            const py::ssize_t P = x_hat.shape(1);
            need(u.array(), {P}, "u");
            const py::ssize_t d = inputs.ndim() == 2 ? inputs.shape(0) : 0;
            if (d < 1) throw py::value_error("inputs must hold at least one input (delay >= 1)");
            double* in = buffer(inputs, d, P, "inputs");
            double* dt_in = buffer(dt_inputs, d, P, "dt_inputs");
            Array x_next({py::ssize_t{3}, P});
            o.advance(x_hat.data(), u.data(), static_cast<int>(d), static_cast<int>(P), in, dt_in,
                      x_next.mutable_data());
            return x_next;
          },
          py::arg("x_hat"), py::arg("u"), py::arg("inputs").noconvert(), py::arg("dt_inputs").noconvert(),
          "x_hat(k + 1) = A0 x_hat(k) + b u(k); the buffers (d, P) shift by one input, in place");

  py::class_<lipm::Preview>(m, "LipmPreview", "The preview control law of both planes (native/lipm.hpp)")
      .def(py::init([](double GI, const Array& Gx, const Array& Gd) {
             lipm::Preview pr;
             pr.GI = GI;
             copy_to(Gx, pr.Gx, {3}, "Gx");
             need(Gd, {-1}, "Gd");
             if (Gd.size() < 1) throw py::value_error("Gd must hold N + 1 >= 1 gains");
             pr.Gd.assign(Gd.data(), Gd.data() + Gd.size());
             return pr;
           }),
           py::arg("GI"), py::arg("Gx"), py::arg("Gd"))
      .def(py::pickle(
          [](const lipm::Preview& pr) {
            return py::make_tuple(pr.GI, std::vector<double>(pr.Gx, pr.Gx + 3), pr.Gd);
          },
          [](const py::tuple& t) {
            if (t.size() != 3) throw py::value_error("not a LipmPreview state");
            lipm::Preview pr;
            const auto Gx = t[1].cast<std::vector<double>>();
            if (Gx.size() != 3) throw py::value_error("not a LipmPreview state");
            pr.GI = t[0].cast<double>();
            std::copy(Gx.begin(), Gx.end(), pr.Gx);
            pr.Gd = t[2].cast<std::vector<double>>();
            return pr;
          }))
      .def(
          "step",
          [](const lipm::Preview& pr, const py::object& x_, const py::object& integral_, const py::object& ref_,
             const py::object& D_, const py::object& S_, long k, double scale) {
            const Doubles x(x_, true), integral(integral_, true), ref(ref_, true), D(D_, true), S(S_, true);
            need(x.array(), {3, -1}, "x");
            const py::ssize_t P = x.shape(1);
            need(integral.array(), {P}, "integral");
            need(ref.array(), {-1, P}, "ref");
            const py::ssize_t n = ref.shape(0);
            const long N = static_cast<long>(pr.Gd.size()) - 1;
            if (n < N + 2) throw py::value_error("ref must hold at least N + 2 = " + std::to_string(N + 2) + " frames");
            if (k < 0) throw py::value_error("frame k must be >= 0");
            if (scale > 0.0) {
              need(D.array(), {n}, "D");
              need(S.array(), {n, P}, "S");
            }
            Array u(P), integral_next(P);
            pr.step(x.data(), integral.data(), ref.data(), D.data(), S.data(), static_cast<long>(n), k, scale,
                    static_cast<int>(P), u.mutable_data(), integral_next.mutable_data());
            return py::make_tuple(u, integral_next);
          },
          py::arg("x"), py::arg("integral"), py::arg("ref"), py::arg("D"), py::arg("S"), py::arg("k"),
          py::arg("scale"),
          "(u(k), the new integral) over the window of frames k .. k + N + 1 (scale = m_body g > 0: the body's "
          "reference (D ref - S) / scale; 0: ref)");
}
