// NumPy arrays in and out of the kernels' types, for the bindings (module.cpp, bind_estimator.hpp).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <string>
#include <vector>

#include "kinematics.hpp"

namespace walker::arrays {

namespace py = pybind11;

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IntArray = py::array_t<int, py::array::c_style | py::array::forcecast>;

inline std::string shape_text(const std::vector<py::ssize_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + (shape[i] < 0 ? std::string("n") : std::to_string(shape[i]));
  return s + (shape.size() == 1 ? ",)" : ")");
}

// `a` has `shape` (-1: any length there), else a ValueError naming it and both shapes.
inline void need(const py::array& a, std::vector<py::ssize_t> shape, const char* name) {
  bool ok = a.ndim() == static_cast<py::ssize_t>(shape.size());
  for (size_t i = 0; ok && i < shape.size(); ++i) ok = shape[i] < 0 || a.shape(i) == shape[i];
  if (!ok) {
    const std::vector<py::ssize_t> got(a.shape(), a.shape() + a.ndim());
    throw py::value_error(std::string(name) + " must have shape " + shape_text(shape) + ", got " + shape_text(got));
  }
}

inline Vec3 vec3(const Array& a, const char* name) {
  need(a, {3}, name);
  const double* d = a.data();
  return {d[0], d[1], d[2]};
}

inline Mat3 mat3(const Array& a, const char* name) {
  need(a, {3, 3}, name);
  Mat3 R;
  const double* d = a.data();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) R.m[i][j] = d[3 * i + j];
  return R;
}

inline Array array_of(const Vec3& v) {
  Array out(3);
  std::copy(v.begin(), v.end(), out.mutable_data());
  return out;
}

inline Array array_of(const Mat3& R) {
  Array out({3, 3});
  double* d = out.mutable_data();
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) d[3 * i + j] = R.m[i][j];
  return out;
}

template <typename T, typename A>
std::vector<T> vec(const A& a) {
  return std::vector<T>(a.data(), a.data() + a.size());
}

}  // namespace walker::arrays
