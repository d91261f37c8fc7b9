// NumPy arrays in and out of the kernels' types, for the bindings (module.cpp, bind_*.hpp).
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <algorithm>
#include <string>
#include <utility>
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

// `a` as an array the kernel writes into: float64, C-contiguous, writeable (no silent copy) and of `shape` (-1: any
// length there), else a ValueError naming it.
inline py::array written(const py::array& a, std::vector<py::ssize_t> shape, const char* name) {
  if (!py::isinstance<py::array_t<double>>(a)) throw py::value_error(std::string(name) + " must be a float64 array");
  if (!(a.flags() & py::array::c_style)) throw py::value_error(std::string(name) + " must be C-contiguous");
  if (!a.writeable()) throw py::value_error(std::string(name) + " must be writeable");
  need(a, std::move(shape), name);
  return a;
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

// A float64 array argument of a per-tick binding (the estimator's, the IK's, the LIPM's), read without pybind11's
// array caster, which builds an empty array for every such parameter and then converts through numpy's
// PyArray_FromAny even an argument that needs no conversion. An array of doubles is read in place: in C order only
// when `contiguous` (the kernel takes a pointer), in any layout otherwise (read through at(), e.g. the
// column-major rotations of Pinocchio's SE3). Anything else is converted into a copy held here, as an Array
// parameter converts it (numpy's rules: any numbers, any layout).
class Doubles {
 public:
  Doubles(py::handle h, bool contiguous) {
    using AnyLayout = py::array_t<double, py::array::forcecast>;
    if (contiguous ? Array::check_(h) : AnyLayout::check_(h)) {
      held_ = py::reinterpret_borrow<py::object>(h);
    } else {
      held_ = Array::ensure(h);
      if (!held_) throw py::type_error("expected an array of numbers");
    }
    const auto a = py::reinterpret_borrow<py::array>(held_);  // (py::array's own default is an empty array)
    data_ = static_cast<const char*>(a.data());
    ndim_ = a.ndim();
    size_ = a.size();
    for (py::ssize_t k = 0; k < std::min<py::ssize_t>(ndim_, 2); ++k) {
      shape_[k] = a.shape(k);
      strides_[k] = a.strides(k);
    }
  }
  py::array array() const { return py::reinterpret_borrow<py::array>(held_); }  // the array read
  py::ssize_t ndim() const { return ndim_; }
  py::ssize_t size() const { return size_; }
  py::ssize_t shape(int k) const { return shape_[k]; }
  // the entries in C order (`contiguous`, or a converted copy)
  const double* data() const { return reinterpret_cast<const double*>(data_); }
  // entry i of a 1-D, (i, j) of a 2-D array, through the strides
  double at(py::ssize_t i) const { return *reinterpret_cast<const double*>(data_ + i * strides_[0]); }
  double at(py::ssize_t i, py::ssize_t j) const {
    return *reinterpret_cast<const double*>(data_ + i * strides_[0] + j * strides_[1]);
  }

 private:
  py::object held_;  // the array read (a converted copy: its owner)
  const char* data_ = nullptr;
  py::ssize_t ndim_ = 0, size_ = 0, shape_[2] = {0, 0}, strides_[2] = {0, 0};
};

}  // namespace walker::arrays
