#include "dexphase/control/model/grasp.hpp"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

namespace dexphase::control {
namespace {

using Matrix6d = Eigen::Matrix<double, 6, 6>;

Eigen::Matrix3d skew(const Eigen::Vector3d& r) {
  Eigen::Matrix3d S;
  S << 0.0, -r.z(), r.y(), r.z(), 0.0, -r.x(), -r.y(), r.x(), 0.0;
  return S;
}

// pseudo-inverse of a symmetric PSD matrix through its eigen-decomposition; also the rank
template <int N>
Eigen::Matrix<double, N, N> pinv_psd(const Eigen::Matrix<double, N, N>& A, double rel_tol, int* rank) {
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>> es(A);
  const auto& lambda = es.eigenvalues();
  const double top = lambda.cwiseAbs().maxCoeff();
  Eigen::Matrix<double, N, 1> inv = Eigen::Matrix<double, N, 1>::Zero();
  int r = 0;
  for (int i = 0; i < N; ++i) {
    if (top > 0.0 && lambda[i] > rel_tol * top) {
      inv[i] = 1.0 / lambda[i];
      ++r;
    }
  }
  if (rank) *rank = r;
  return es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
}

}  // namespace

Eigen::Matrix3d pinv_psd3(const Eigen::Matrix3d& A, double rel_tol) { return pinv_psd<3>(A, rel_tol, nullptr); }

// --- GraspMatrix ---

GraspMatrix::GraspMatrix(int contacts, double rank_tolerance) : n_(contacts), tol_(rank_tolerance) {
  if (contacts < 1) throw std::invalid_argument("GraspMatrix: needs at least one contact, got " + std::to_string(contacts));
  const int m = 3 * n_;
  G_ = Eigen::Matrix<double, 6, Eigen::Dynamic>::Zero(6, m);
  Gp_ = Eigen::Matrix<double, Eigen::Dynamic, 6>::Zero(m, 6);
  P_int_ = Eigen::MatrixXd::Zero(m, m);
  E_ = Eigen::MatrixXd::Zero(m, n_ * (n_ - 1) / 2);
}

void GraspMatrix::update(const Points3& p_B, const Eigen::Vector3d& o_B) {
  if (p_B.cols() != n_)
    throw std::invalid_argument("GraspMatrix::update: expected " + std::to_string(n_) + " contact points, got " +
                                std::to_string(p_B.cols()));
  // G, and G G^T block by block (fixed-size arithmetic: nothing allocates)
  Matrix6d GGt = Matrix6d::Zero();
  for (int i = 0; i < n_; ++i) {
    const Eigen::Matrix3d S = skew(p_B.col(i) - o_B);
    G_.block<3, 3>(0, 3 * i).setIdentity();
    G_.block<3, 3>(3, 3 * i) = S;
    GGt.block<3, 3>(0, 0) += Eigen::Matrix3d::Identity();
    GGt.block<3, 3>(0, 3) += S.transpose();
    GGt.block<3, 3>(3, 0) += S;
    GGt.block<3, 3>(3, 3) += S * S.transpose();
  }
  const Matrix6d M = pinv_psd<6>(GGt, tol_, &rank_);
  // G^+ = G^T (G G^T)^+, a 3x6 block per contact
  for (int i = 0; i < n_; ++i) {
    const Eigen::Matrix3d S = G_.block<3, 3>(3, 3 * i);
    Gp_.block<3, 6>(3 * i, 0) = M.topRows<3>() + S.transpose() * M.bottomRows<3>();
  }
  // I - G^+ G
  for (int i = 0; i < n_; ++i) {
    const Eigen::Matrix<double, 3, 6> Gpi = Gp_.block<3, 6>(3 * i, 0);
    for (int j = 0; j < n_; ++j) {
      const Eigen::Matrix3d Sj = G_.block<3, 3>(3, 3 * j);
      Eigen::Matrix3d b = -(Gpi.leftCols<3>() + Gpi.rightCols<3>() * Sj);
      if (i == j) b += Eigen::Matrix3d::Identity();
      P_int_.block<3, 3>(3 * i, 3 * j) = b;
    }
  }
  // pairwise squeeze directions
  int k = 0;
  for (int i = 0; i < n_; ++i) {
    for (int j = i + 1; j < n_; ++j, ++k) {
      Eigen::Vector3d e = p_B.col(j) - p_B.col(i);
      const double len = e.norm();
      e = len > 0.0 ? Eigen::Vector3d(e / len) : Eigen::Vector3d::Zero();
      E_.col(k).setZero();
      E_.col(k).segment<3>(3 * i) = e;
      E_.col(k).segment<3>(3 * j) = -e;
    }
  }
}

void GraspMatrix::distribute(const Wrench& W, Eigen::VectorXd& f) const {
  if (f.size() != 3 * n_) f.resize(3 * n_);
  for (int i = 0; i < n_; ++i) f.segment<3>(3 * i) = Gp_.block<3, 6>(3 * i, 0) * W;
}

void GraspMatrix::project_internal(const Eigen::VectorXd& f_in, Eigen::VectorXd& f_out) const {
  if (f_out.size() != 3 * n_) f_out.resize(3 * n_);
  for (int i = 0; i < n_; ++i) {
    Eigen::Vector3d acc = Eigen::Vector3d::Zero();
    for (int j = 0; j < n_; ++j) acc += P_int_.block<3, 3>(3 * i, 3 * j) * f_in.segment<3>(3 * j);
    f_out.segment<3>(3 * i) = acc;
  }
}

Wrench GraspMatrix::wrench(const Eigen::VectorXd& f) const {
  Wrench W = Wrench::Zero();
  for (int i = 0; i < n_; ++i) W += G_.block<6, 3>(0, 3 * i) * f.segment<3>(3 * i);
  return W;
}

// --- ObjectFrameEstimator ---

ObjectFrameEstimator::ObjectFrameEstimator(int contacts) : n_(contacts) {
  if (contacts < 2)
    throw std::invalid_argument("ObjectFrameEstimator: needs at least two contacts, got " + std::to_string(contacts));
}

void ObjectFrameEstimator::update(const Points3& p_B, const Points3& v_B) {
  if (p_B.cols() != n_ || v_B.cols() != n_)
    throw std::invalid_argument("ObjectFrameEstimator::update: expected " + std::to_string(n_) + " contacts");
  c_.setZero();
  v_.setZero();
  for (int i = 0; i < n_; ++i) {
    c_ += p_B.col(i);
    v_ += v_B.col(i);
  }
  c_ /= n_;
  v_ /= n_;

  // angular velocity: least squares of v_i - v_c = w x r_i
  Eigen::Matrix3d A = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  for (int i = 0; i < n_; ++i) {
    const Eigen::Vector3d r = p_B.col(i) - c_;
    A += r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose();
    b += r.cross(v_B.col(i) - v_);
  }
  w_ = pinv_psd3(A) * b;

  if (n_ == 2) {
    // the line through the contacts; the frame's other axes only complete it
    Eigen::Vector3d e = p_B.col(1) - p_B.col(0);
    axis_ = e.norm() > 0.0 ? Eigen::Vector3d(e.normalized()) : Eigen::Vector3d::UnitX();
    Eigen::Index k = 0;
    axis_.cwiseAbs().minCoeff(&k);
    const Eigen::Vector3d z = axis_.cross(Eigen::Vector3d::Unit(k)).normalized();
    R_.col(0) = axis_;
    R_.col(1) = z.cross(axis_);
    R_.col(2) = z;
    return;
  }
  // the Newell normal of the contacts as a polygon in finger order
  Eigen::Vector3d z = Eigen::Vector3d::Zero();
  for (int i = 0; i < n_; ++i) z += (p_B.col(i) - c_).cross(p_B.col((i + 1) % n_) - c_);
  z = z.norm() > 0.0 ? Eigen::Vector3d(z.normalized()) : Eigen::Vector3d::UnitZ();
  Eigen::Vector3d x = p_B.col(0) - c_;
  x -= z * z.dot(x);
  if (x.norm() <= 0.0) x = z.unitOrthogonal();
  x.normalize();
  axis_ = z;
  R_.col(0) = x;
  R_.col(1) = z.cross(x);
  R_.col(2) = z;
}

Eigen::Vector3d ObjectFrameEstimator::rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

Eigen::Matrix3d ObjectFrameEstimator::rotation_matrix(const Eigen::Vector3d& rv) {
  const double angle = rv.norm();
  if (angle <= 0.0) return Eigen::Matrix3d::Identity();
  return Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix();
}

Eigen::Vector3d ObjectFrameEstimator::orientation_coords() const {
  return n_ == 2 ? axis_ : rotation_vector(R_);
}

Eigen::Vector3d ObjectFrameEstimator::orientation_error(const Eigen::Vector3d& target) const {
  if (n_ == 2) {
    const double len = target.norm();
    return len > 0.0 ? Eigen::Vector3d(axis_.cross(target) / len) : Eigen::Vector3d::Zero();
  }
  return rotation_vector(rotation_matrix(target) * R_.transpose());
}

Eigen::Vector3d ObjectFrameEstimator::angular_velocity_of(const Eigen::Vector3d& x, const Eigen::Vector3d& xd) const {
  if (n_ == 2) {
    // a unit vector e moving at e-dot turns at e x e-dot
    const double len = x.norm();
    return len > 0.0 ? Eigen::Vector3d(x.cross(xd) / (len * len)) : Eigen::Vector3d::Zero();
  }
  return xd;  // the rotation vector's rate (exact for small rotations)
}

}  // namespace dexphase::control
