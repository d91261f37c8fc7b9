// The estimator's floating-base kinematics (base.hpp): Pinocchio's forward pass, CoM and frame placements with the
// base at the origin, then the world frame by the IMU's orientation and the support sole's position.
#include <pinocchio/algorithm/center-of-mass.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/joint-configuration.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/multibody.hpp>

#include <Eigen/Geometry>

#include <cmath>
#include <stdexcept>
#include <string>

#include "base.hpp"
#include "ik_model.hpp"

namespace walker {

struct BaseKinematics::Model {
  pinocchio::Model model;
  pinocchio::Data data;
  Vec q;  // base at the origin, identity orientation; the joints of the last update
  int imu = 0, sole[2] = {0, 0};
  std::vector<int> side, frame;  // per point (set_points)
  std::vector<Eigen::Vector3d> offset;
  std::vector<int> frames;  // the frames each update places: the IMU, the soles, the loose points' frames
};

BaseKinematics::BaseKinematics(const std::string& model, int imu, int left, int right)
    : m_(std::make_unique<Model>()) {
  m_->model = load_model(model);
  const pinocchio::Model& md = m_->model;
  if (md.nq != md.nv + 1 || md.njoints < 2 || md.joints[1].shortname() != "JointModelFreeFlyer")
    throw std::invalid_argument("the model must have a free-flyer root joint and one-degree-of-freedom joints");
  const auto nf = static_cast<int>(md.frames.size());
  for (int f : {imu, left, right})
    if (f < 0 || f >= nf) throw std::invalid_argument("frame id " + std::to_string(f) + " outside [0, " +
                                                      std::to_string(nf) + ")");
  m_->data = pinocchio::Data(md);
  m_->q = pinocchio::neutral(md);
  m_->imu = imu;
  m_->sole[0] = left;
  m_->sole[1] = right;
  m_->frames = {imu, left, right};
}

BaseKinematics::~BaseKinematics() = default;

int BaseKinematics::n_joints() const { return m_->model.nv - 6; }
int BaseKinematics::n_points() const { return static_cast<int>(m_->side.size()); }

void BaseKinematics::set_points(const std::vector<int>& side, const std::vector<int>& frame,
                                const std::vector<Eigen::Vector3d>& offset) {
  const size_t n = side.size();
  if (frame.size() != n || offset.size() != n)
    throw std::invalid_argument("points: side, frame and offset must have one entry per point");
  const auto nf = static_cast<int>(m_->model.frames.size());
  std::vector<int> frames = {m_->imu, m_->sole[0], m_->sole[1]};
  for (size_t i = 0; i < n; ++i) {
    if (side[i] < -1 || side[i] > 1) throw std::invalid_argument("points: side must be -1 (a frame), 0 or 1");
    if (side[i] == -1) {
      if (frame[i] < 0 || frame[i] >= nf) throw std::invalid_argument("points: frame id outside the model");
      frames.push_back(frame[i]);
    }
  }
  m_->side = side;
  m_->frame = frame;
  m_->offset = offset;
  m_->frames = frames;
}

void BaseKinematics::update(const VecRef& joints, const Eigen::Vector4d& quat_wxyz, int support,
                            const Eigen::Vector3d& p_world_sole, BasePose& out) {
  Model& s = *m_;
  const pinocchio::Model& model = s.model;
  pinocchio::Data& data = s.data;
  if (joints.size() != model.nv - 6)
    throw std::invalid_argument("joints must have " + std::to_string(model.nv - 6) + " entries, got " +
                                std::to_string(joints.size()));
  if (support != 0 && support != 1) throw std::invalid_argument("support must be 0 (left) or 1 (right)");
  const double n2 = quat_wxyz.squaredNorm();
  if (!(n2 > 1e-18) || !std::isfinite(n2))
    throw std::invalid_argument("the IMU quaternion must be finite and non-zero to be normalised");
  s.q.tail(model.nv - 6) = joints;
  pinocchio::forwardKinematics(model, data, s.q);
  pinocchio::centerOfMass(model, data, pinocchio::POSITION, false);
  for (int f : s.frames) pinocchio::updateFramePlacement(model, data, f);

  const Eigen::Matrix3d R_world_imu =
      Eigen::Quaterniond(quat_wxyz[0], quat_wxyz[1], quat_wxyz[2], quat_wxyz[3]).normalized().toRotationMatrix();
  const Eigen::Matrix3d R = R_world_imu * data.oMf[s.imu].rotation().transpose();
  const Eigen::Vector3d p = p_world_sole - R * data.oMf[s.sole[support]].translation();
  out.R = R;
  out.p = p;
  out.com = p + R * data.com[0];
  const pinocchio::SE3 M_world_base(R, p);
  pinocchio::SE3 placement[2];
  for (int k = 0; k < 2; ++k) {
    placement[k] = M_world_base * data.oMf[s.sole[k]];
    out.sole[k] = placement[k].toHomogeneousMatrix();
  }
  const auto n = static_cast<Eigen::Index>(s.side.size());
  out.points.resize(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    const int k = s.side[static_cast<size_t>(i)];
    if (k >= 0)
      out.points.row(i) = placement[k].act(s.offset[static_cast<size_t>(i)]).transpose();
    else
      out.points.row(i) = (p + R * data.oMf[s.frame[static_cast<size_t>(i)]].translation()).transpose();
  }
}

}  // namespace walker
