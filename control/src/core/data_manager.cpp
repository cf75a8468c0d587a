#include "dexphase/control/core/data_manager.hpp"

#include <stdexcept>

#include "dexphase/control/model/geometry.hpp"

namespace dexphase::control {

void CommandContext::resize(int fingers) {
  tip_velocity_B = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, fingers);
  tip_acceleration_B = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, fingers);
  desired_force_n = Eigen::VectorXd::Zero(fingers);
  object_velocity_B.setZero();
  object_acceleration_B.setZero();
  tip_setpoint_B = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, fingers);
  force_normal_B = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, fingers);
  tip_tick.assign(static_cast<std::size_t>(fingers), kNever);
  object_setpoint.setZero();
  object_setpoint_size = 0;
  object_fingers = 0;
  object_tick = kNever;
}

DataManager::DataManager(const HandModel& hand, const SensorLayout& layout, double control_period_s,
                         const Eigen::Vector3d& g_B)
    : hand_(hand), layout_(layout), dt_s_(control_period_s), g_B_(g_B) {
  if (layout.dof != hand.dof())
    throw std::invalid_argument("DataManager: sensor layout has " + std::to_string(layout.dof) +
                                " joints but the hand model has " + std::to_string(hand.dof()));
  if (layout.fingers != static_cast<int>(hand.fingers().size()))
    throw std::invalid_argument("DataManager: sensor layout has " + std::to_string(layout.fingers) +
                                " fingers but the hand model has " + std::to_string(hand.fingers().size()));
  frame_.resize(layout);
  X_BL_.assign(hand.links().size(), Eigen::Isometry3d::Identity());
  const std::size_t nf = hand.fingers().size();
  p_tip_B_.assign(nf, Eigen::Vector3d::Zero());
  v_tip_B_.assign(nf, Eigen::Vector3d::Zero());
  J_tip_B_.assign(nf, Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, hand.dof()));
  tau_g_ = Eigen::VectorXd::Zero(hand.dof());
  context_.resize(static_cast<int>(nf));
  // kinematics at q = 0 so that readers before the first update see a valid state
  update(std::chrono::nanoseconds(0), frame_);
  ticks_ = 0;
}

int DataManager::add_feature(const std::string& name, FeatureKind kind, std::unique_ptr<Feature> feature) {
  if (feature_index(name) >= 0) throw std::invalid_argument("DataManager: duplicate feature `" + name + "`");
  if (!feature) throw std::invalid_argument("DataManager: feature `" + name + "` is null");
  feature_names_.push_back(name);
  feature_kinds_.push_back(kind);
  features_.push_back(std::move(feature));
  values_.push_back(0.0);
  return static_cast<int>(features_.size()) - 1;
}

int DataManager::feature_index(const std::string& name) const {
  for (std::size_t i = 0; i < feature_names_.size(); ++i)
    if (feature_names_[i] == name) return static_cast<int>(i);
  return -1;
}

void DataManager::reset() {
  for (auto& f : features_) f->reset();
  for (auto& v : values_) v = 0.0;
  ticks_ = 0;
  // the command context's stamps count ticks too
  context_.resize(static_cast<int>(hand_.fingers().size()));
}

void DataManager::note_world_marks(std::uint64_t marks, std::chrono::nanoseconds t) {
  if (geometry_) geometry_->note_marks(marks, std::chrono::duration<double>(t).count());
}

void DataManager::set_geometry(Geometry* geometry, const Eigen::Isometry3d& X_WB) {
  geometry_ = geometry;
  X_WB_ = X_WB;
}

void DataManager::update(std::chrono::nanoseconds t, const SensorFrame& frame) {
  frame_ = frame;  // into preallocated storage (same layout: no allocation)
  t_s_ = std::chrono::duration<double>(t).count();
  ++ticks_;

  // kinematics
  hand_.forward_kinematics(frame_.q, X_BL_);
  const auto& fingers = hand_.fingers();
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    const Finger& fg = fingers[f];
    p_tip_B_[f] = X_BL_[static_cast<std::size_t>(fg.tip_link)] * fg.p_tip_L;
    hand_.point_jacobian(X_BL_, fg.tip_link, fg.p_tip_L, J_tip_B_[f]);
    v_tip_B_[f].noalias() = J_tip_B_[f] * frame_.qd;
  }
  hand_.gravity_torques(X_BL_, g_B_, tau_g_);
  if (geometry_) geometry_->update(X_WB_, X_BL_, t_s_);

  // features, once each, in declaration order
  for (std::size_t i = 0; i < features_.size(); ++i) values_[i] = features_[i]->update(*this);
}

Eigen::Vector3d DataManager::tip_force_B(int finger) const {
  const Finger& fg = hand_.fingers()[static_cast<std::size_t>(finger)];
  return X_BL_[static_cast<std::size_t>(fg.tip_link)].linear() * frame_.tip_force.col(finger);
}

}  // namespace dexphase::control
