// The floating-base kinematics of the state estimator (walker/estimation/base.py), compiled over Pinocchio:
//
//     R_world_base = R_world_imu  base_R_imu^T                    (R_world_imu: the IMU quaternion, Eigen's)
//     p_world_base = p_world_sole - R_world_base base_p_sole      (the support sole's world position)
//     c            = p_world_base + R_world_base base_c(q_joints)
//
// from one forward pass with the base at the origin (pinocchio::forwardKinematics, pinocchio::centerOfMass,
// pinocchio::updateFramePlacement of the frames it reads), then the soles' world placements (pinocchio::SE3
// products) and the world positions of the estimator's points: a point rigid on a sole at its offset in the sole
// frame, any other point at its frame's origin. Only Eigen types here, as in ik.hpp.
#pragma once

#include <Eigen/Core>

#include <memory>
#include <string>
#include <vector>

#include "ik.hpp"

namespace walker {

// The world frame results of one update (row-major blocks, as NumPy has them).
struct BasePose {
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R;              // R_world_base
  Eigen::Vector3d p, com;                                     // p_world_base, the CoM
  Eigen::Matrix<double, 4, 4, Eigen::RowMajor> sole[2];       // homogeneous world placements: left, right
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points;  // (n_points, 3)
};

class BaseKinematics {
 public:
  // model: pinocchio::Model::saveToString of the Python side's model (frames included); imu, left, right: frame ids.
  BaseKinematics(const std::string& model, int imu, int left, int right);
  ~BaseKinematics();
  BaseKinematics(const BaseKinematics&) = delete;
  BaseKinematics& operator=(const BaseKinematics&) = delete;

  int n_joints() const;
  int n_points() const;

  // The points: side[i] = 0 (left) or 1 (right): rigid on that sole at offset[i] in the sole frame; side[i] = -1:
  // the origin of frame frame[i].
  void set_points(const std::vector<int>& side, const std::vector<int>& frame,
                  const std::vector<Eigen::Vector3d>& offset);

  // The base with sole `support` (0 left, 1 right) at p_world_sole, for joint angles `joints` (model order) and the
  // IMU orientation quat_wxyz (normalised here; std::invalid_argument if it is not finite or has norm^2 <= 1e-18).
  void update(const VecRef& joints, const Eigen::Vector4d& quat_wxyz, int support, const Eigen::Vector3d& p_world_sole,
              BasePose& out);

 private:
  struct Model;
  std::unique_ptr<Model> m_;
};

}  // namespace walker
