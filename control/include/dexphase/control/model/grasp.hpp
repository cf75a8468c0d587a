// Grasp analysis for point contacts with friction, and the object frame estimated from
// the fingertip contacts. Used by the cooperative object impedance law
// (docs/control-laws.md); usable on its own.
//
// Conventions: n contact points p_i in B. f_i is the force contact i applies to the
// object, in B; f = [f_1; ...; f_n] (3n). The object wrench about the reference point o,
// W = [F; M] (N, N m), is W = G f with
//
//   G = [ I        I       ...  I       ]      r_i = p_i - o
//       [ [r_1]x   [r_2]x  ...  [r_n]x  ]
//
// G^+ is the Moore-Penrose pseudo-inverse, G^+ = G^T (G G^T)^+: f = G^+ W is the
// smallest set of contact forces that produces W (its part in range(G): two contacts
// cannot exert a moment about the line through them). Internal forces are null(G): they
// squeeze the object and produce no net wrench (Nagai and Yoshikawa). Nothing here
// allocates after construction.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace dexphase::control {

using Wrench = Eigen::Matrix<double, 6, 1>;
using Points3 = Eigen::Matrix<double, 3, Eigen::Dynamic>;

class GraspMatrix {
 public:
  // Preallocates for `contacts` (>= 1) contacts; throws std::invalid_argument otherwise.
  // Eigenvalues of G G^T below `rank_tolerance` x the largest count as zero.
  explicit GraspMatrix(int contacts, double rank_tolerance = 1e-9);

  int contacts() const { return n_; }

  // Recompute everything below for contact points p_B (3 x contacts) about the
  // reference point o_B (realtime). Throws std::invalid_argument on a size mismatch.
  void update(const Points3& p_B, const Eigen::Vector3d& o_B);

  const Eigen::Matrix<double, 6, Eigen::Dynamic>& G() const { return G_; }       // 6 x 3n
  const Eigen::Matrix<double, Eigen::Dynamic, 6>& G_pinv() const { return Gp_; }  // 3n x 6
  // I - G^+ G (3n x 3n): projects contact forces onto the internal forces.
  const Eigen::MatrixXd& internal_projector() const { return P_int_; }
  // Pairwise squeeze forces (3n x n(n-1)/2): column k for the k-th pair (i, j), i < j in
  // lexicographic order, holds +e_ij at contact i and -e_ij at contact j, with
  // e_ij = (p_j - p_i) / |p_j - p_i| (zero for coincident points). A positive
  // coefficient pushes i and j toward each other; every column is in null(G).
  const Eigen::MatrixXd& pair_basis() const { return E_; }
  // Rank of G: 3 for one contact, 5 for two, 6 for three or more not on one line.
  int rank() const { return rank_; }

  // f = G^+ W (realtime; `f` is resized only when its size is wrong).
  void distribute(const Wrench& W, Eigen::VectorXd& f) const;
  // f_out = (I - G^+ G) f_in (realtime).
  void project_internal(const Eigen::VectorXd& f_in, Eigen::VectorXd& f_out) const;
  // W = G f (realtime).
  Wrench wrench(const Eigen::VectorXd& f) const;

 private:
  int n_;
  double tol_;
  int rank_ = 0;
  Eigen::Matrix<double, 6, Eigen::Dynamic> G_;
  Eigen::Matrix<double, Eigen::Dynamic, 6> Gp_;
  Eigen::MatrixXd P_int_;
  Eigen::MatrixXd E_;
};

// The object frame estimated from the fingertip contact points (no object sensing: the
// controller only knows where its fingertips are).
//
//   position      the centroid c of the contacts; velocity: the mean tip velocity.
//   orientation   2 contacts: the unit line direction e = (p_2 - p_1) / |p_2 - p_1|
//                 (rotation about that line is neither observable nor controllable
//                 with two point contacts);
//                 3+ contacts: R_B = [x y z], z the normal of the contacts' plane
//                 (least squares for 4+), oriented so that contacts 1, 2, 3 turn
//                 counter-clockwise about it; x from c toward contact 1 in that plane;
//                 y = z cross x.
//   angular velocity  the least-squares omega of v_i - v_c = omega x (p_i - c); with
//                 two contacts, its part perpendicular to e.
//
// Orientation coordinates (3 numbers, the setpoint's orientation part): e itself for two
// contacts, the rotation vector of R_B (angle x axis) for three or more.
class ObjectFrameEstimator {
 public:
  // Preallocates for `contacts` (>= 2) contacts; throws std::invalid_argument otherwise.
  explicit ObjectFrameEstimator(int contacts);

  int contacts() const { return n_; }
  // Estimate from contact positions and velocities (3 x contacts each; realtime).
  void update(const Points3& p_B, const Points3& v_B);

  const Eigen::Vector3d& position_B() const { return c_; }
  const Eigen::Vector3d& velocity_B() const { return v_; }
  const Eigen::Vector3d& angular_velocity_B() const { return w_; }
  // Two contacts: the line direction e. Three or more: the z axis of R_B.
  const Eigen::Vector3d& axis_B() const { return axis_; }
  // Three or more contacts: the frame; two contacts: a frame whose x axis is e.
  const Eigen::Matrix3d& R_B() const { return R_; }

  // The orientation coordinates of the estimate (see above).
  Eigen::Vector3d orientation_coords() const;
  // The rotation (axis x angle, in B) that takes the estimate to the orientation given
  // by coordinates `target`: two contacts: e x e_d / |e_d| (sin of the angle, perpendicular
  // to e); three or more: log(R(target) R_B^T).
  Eigen::Vector3d orientation_error(const Eigen::Vector3d& target) const;
  // The angular velocity (B) that orientation coordinates `x` moving at `xd` stand for.
  Eigen::Vector3d angular_velocity_of(const Eigen::Vector3d& x, const Eigen::Vector3d& xd) const;
  // Orientation coordinates of rotation matrix R (three or more contacts).
  static Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R);
  static Eigen::Matrix3d rotation_matrix(const Eigen::Vector3d& rotation_vector);

 private:
  int n_;
  Eigen::Vector3d c_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d axis_ = Eigen::Vector3d::UnitX();
  Eigen::Matrix3d R_ = Eigen::Matrix3d::Identity();
};

// The pseudo-inverse of a symmetric positive semi-definite 3x3 matrix (eigenvalues below
// `rel_tol` x the largest are dropped). Realtime.
Eigen::Matrix3d pinv_psd3(const Eigen::Matrix3d& A, double rel_tol = 1e-9);

}  // namespace dexphase::control
