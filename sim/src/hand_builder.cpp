// sim::World: the hand's multibody, built from the HandModel (the scene's URDF): links
// in Bullet's parent-first order, their shapes and surfaces, joint limits, the couplings
// of mimic followers to their leaders, initial joint positions and the fingertips' skin
// sensing axes.
#include <BulletCollision/CollisionShapes/btCompoundShape.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "bullet_convert.hpp"
#include "world_impl.hpp"

namespace dexphase::sim {

using detail::make_primitive;
using detail::tag;
using detail::to_bt;
using control::JointType;
using control::Shape;

namespace {

// A mimic coupling is one of Bullet's gear rows between the follower (A) and its leader
// (B): it holds q_A + ratio q_B = target, as the velocity qd_A + ratio qd_B = 0 with the
// position error fed back at this erp times the solver's. ratio = -multiplier and
// target = offset give q_f = multiplier q_l + offset. The row's impulse is bounded per
// substep (N m s or N s): far above what a finger's actuator gives, so the coupling holds
// under load.
constexpr double kCouplingErp = 1.0;
constexpr double kCouplingMaxImpulse = 1e4;

// principal frame P of a link's inertia: X_LP (origin at the CoM) and the diagonal inertia
void principal_frame(const control::Inertial& in, Eigen::Isometry3d& X_LP, Eigen::Vector3d& I_P) {
  const Eigen::Matrix3d& I = in.inertia_C;
  Eigen::Matrix3d R_CP = Eigen::Matrix3d::Identity();
  const bool diagonal = I(0, 1) == 0.0 && I(0, 2) == 0.0 && I(1, 2) == 0.0 && I(1, 0) == 0.0 && I(2, 0) == 0.0 &&
                        I(2, 1) == 0.0;
  if (diagonal) {
    I_P = I.diagonal();
  } else {
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(0.5 * (I + I.transpose()));
    R_CP = es.eigenvectors();
    if (R_CP.determinant() < 0.0) R_CP.col(2) = -R_CP.col(2);
    I_P = es.eigenvalues();
  }
  X_LP = in.X_LC;
  X_LP.rotate(R_CP);
}

// A hand link's collider that does not collide with the links of its own rigid body
// (links joined by fixed joints), as physics engines that merge fixed links behave.
class HandLinkCollider final : public btMultiBodyLinkCollider {
 public:
  HandLinkCollider(btMultiBody* mb, int bl, int body) : btMultiBodyLinkCollider(mb, bl), body_(body) {}
  bool checkCollideWithOverride(const btCollisionObject* co) const override {
    // every collider of the hand's multibody is a HandLinkCollider
    const btMultiBodyLinkCollider* other = btMultiBodyLinkCollider::upcast(co);
    if (other && other->m_multiBody == m_multiBody && static_cast<const HandLinkCollider*>(other)->body_ == body_)
      return false;
    return btMultiBodyLinkCollider::checkCollideWithOverride(co);
  }

 private:
  int body_;  // HandModel index of the link heading the rigid body
};

}  // namespace

void World::Impl::place_followers() {
  for (const Follower& f : followers) {
    const int leader = dof_bl[static_cast<std::size_t>(f.dof)];
    mb->setJointPos(f.bl, f.multiplier * mb->getJointPos(leader) + f.offset);
    mb->setJointVel(f.bl, f.multiplier * mb->getJointVel(leader));
  }
}

btCollisionShape* World::Impl::link_shape(int link) {
  const control::Link& L = hand.links()[static_cast<std::size_t>(link)];
  if (L.collisions.empty()) return nullptr;
  const Eigen::Isometry3d P_L = X_LP[static_cast<std::size_t>(link)].inverse();
  const std::string what = "hand link " + L.name;
  if (L.collisions.size() == 1) {
    const Eigen::Isometry3d X_PS = P_L * L.collisions[0].X_LS;
    if (X_PS.isApprox(Eigen::Isometry3d::Identity(), 1e-14))
      return own(make_primitive(L.collisions[0].type, L.collisions[0].size, what, L.collisions[0].mesh.get()));
  }
  auto compound = std::make_unique<btCompoundShape>(false, static_cast<int>(L.collisions.size()));
  for (const Shape& s : L.collisions) {
    btCollisionShape* child = own(make_primitive(s.type, s.size, what, s.mesh.get()));
    compound->addChildShape(to_bt(P_L * s.X_LS), child);
  }
  return own(std::move(compound));
}

void World::Impl::build_hand() {
  const auto& links = hand.links();
  const auto& joints = hand.joints();
  const std::size_t nl = links.size();
  X_LP.resize(nl);
  std::vector<Eigen::Vector3d> I_P(nl);
  for (std::size_t i = 0; i < nl; ++i) principal_frame(links[i].inertial, X_LP[i], I_P[i]);

  // Bullet wants a link's parent before the link: order the joints so
  std::vector<int> order;
  std::vector<char> placed(joints.size(), 0);
  link_bl.assign(nl, -2);
  link_bl[0] = -1;
  while (order.size() < joints.size()) {
    const std::size_t before = order.size();
    for (std::size_t j = 0; j < joints.size(); ++j) {
      if (placed[j] || link_bl[static_cast<std::size_t>(joints[j].parent_link)] == -2) continue;
      placed[j] = 1;
      link_bl[static_cast<std::size_t>(joints[j].child_link)] = static_cast<int>(order.size());
      order.push_back(static_cast<int>(j));
    }
    if (order.size() == before) throw std::invalid_argument("sim::World: the hand's joints do not form a tree");
  }
  bl_link.assign(order.size(), -1);
  for (std::size_t i = 0; i < nl; ++i)
    if (link_bl[i] >= 0) bl_link[static_cast<std::size_t>(link_bl[i])] = static_cast<int>(i);

  const control::Inertial& root = links[0].inertial;
  mb = std::make_unique<btMultiBody>(static_cast<int>(order.size()), root.mass_kg, to_bt(I_P[0]), true, false);
  mb->setBaseWorldTransform(to_bt(X_WB * X_LP[0]));

  dof_bl.assign(static_cast<std::size_t>(hand.dof()), -1);
  for (std::size_t k = 0; k < order.size(); ++k) {
    const control::Joint& j = joints[static_cast<std::size_t>(order[k])];
    const auto lp = static_cast<std::size_t>(j.parent_link), lc = static_cast<std::size_t>(j.child_link);
    const int parent = link_bl[lp];
    const Eigen::Matrix3d R_LpPp = X_LP[lp].linear(), R_LcPc = X_LP[lc].linear();
    // child's Bullet frame in the parent's at q = 0; Bullet wants the inverse rotation
    const Eigen::Matrix3d R_PpPc = R_LpPp.transpose() * j.X_PJ.linear() * R_LcPc;
    const btQuaternion rot_parent_to_this = to_bt(Eigen::Quaterniond(Eigen::Matrix3d(R_PpPc.transpose())));
    const Eigen::Vector3d parent_com_to_pivot = R_LpPp.transpose() * (j.X_PJ.translation() - X_LP[lp].translation());
    const Eigen::Vector3d pivot_to_com = R_LcPc.transpose() * X_LP[lc].translation();
    const Eigen::Vector3d axis = R_LcPc.transpose() * j.axis_J;
    const double mass = links[lc].inertial.mass_kg;
    const int bl = static_cast<int>(k);
    switch (j.type) {
      case JointType::kRevolute:
        mb->setupRevolute(bl, mass, to_bt(I_P[lc]), parent, rot_parent_to_this, to_bt(axis), to_bt(parent_com_to_pivot),
                          to_bt(pivot_to_com), true);
        break;
      case JointType::kPrismatic:
        mb->setupPrismatic(bl, mass, to_bt(I_P[lc]), parent, rot_parent_to_this, to_bt(axis),
                           to_bt(parent_com_to_pivot), to_bt(pivot_to_com), true);
        break;
      case JointType::kFixed:
        mb->setupFixed(bl, mass, to_bt(I_P[lc]), parent, rot_parent_to_this, to_bt(parent_com_to_pivot),
                       to_bt(pivot_to_com));
        break;
    }
    if (j.dof >= 0 && !j.is_follower()) dof_bl[static_cast<std::size_t>(j.dof)] = bl;
    if (j.is_follower()) followers.push_back({bl, j.dof, j.mimic_multiplier, j.mimic_offset});
  }
  mb->finalizeMultiDof();
  mb->setLinearDamping(0.0);
  mb->setAngularDamping(0.0);
  mb->setHasSelfCollision(true);
  mb->setCanSleep(false);
  world->addMultiBody(mb.get());

  // fingers: which links belong to which, and the tips
  const auto& fingers = hand.fingers();
  link_finger.assign(nl, -1);
  tip_finger.assign(nl, -1);
  // a link fixed to a finger's link is part of it (one rigid body), and so of its tip
  const auto body_of = [&](int l) { return links[static_cast<std::size_t>(l)].body; };
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    for (int l : fingers[f].links) link_finger[static_cast<std::size_t>(l)] = static_cast<int>(f);
    tip_finger[static_cast<std::size_t>(fingers[f].tip_link)] = static_cast<int>(f);
  }
  for (std::size_t i = 0; i < nl; ++i) {
    const int head = body_of(static_cast<int>(i));
    for (std::size_t f = 0; f < fingers.size(); ++f) {
      const auto& fl = fingers[f].links;
      if (link_finger[i] < 0 && std::any_of(fl.begin(), fl.end(), [&](int l) { return body_of(l) == head; }))
        link_finger[i] = static_cast<int>(f);
      if (tip_finger[i] < 0 && body_of(fingers[f].tip_link) == head) tip_finger[i] = static_cast<int>(f);
    }
  }

  // colliders: the fingertips take the scene's fingertip surface; every hand link its friction
  const control::HandSpec& hs = scene.hand;
  for (std::size_t i = 0; i < nl; ++i) {
    btCollisionShape* shape = link_shape(static_cast<int>(i));
    if (!shape) continue;
    auto col = std::make_unique<HandLinkCollider>(mb.get(), link_bl[i], links[i].body);
    col->setCollisionShape(shape);
    tag(*col, BodyRef::Kind::kHandLink, static_cast<int>(i), link_finger[i]);
    col->setFriction(hs.fingertip_friction);
    col->setRestitution(0.0);
    if (tip_finger[i] >= 0) {
      col->setSpinningFriction(hs.fingertip_spinning_friction);
      if (hs.fingertip_contact)
        col->setContactStiffnessAndDamping(hs.fingertip_contact->stiffness,
                                           hs.fingertip_contact->damping);
    }
    if (link_bl[i] < 0) {
      col->setCollisionFlags(col->getCollisionFlags() | btCollisionObject::CF_STATIC_OBJECT);
      world->addCollisionObject(col.get(), btBroadphaseProxy::StaticFilter,
                                btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
      mb->setBaseCollider(col.get());
    } else {
      world->addCollisionObject(col.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
      mb->getLink(link_bl[i]).m_collider = col.get();
    }
    colliders.push_back(std::move(col));
  }

  // joint limits, followers' with their own
  for (const control::Joint& j : joints) {
    if (j.dof < 0 || !(j.lower < j.upper) || !std::isfinite(j.lower) || !std::isfinite(j.upper)) continue;
    limits.push_back(std::make_unique<btMultiBodyJointLimitConstraint>(mb.get(), link_bl[static_cast<std::size_t>(j.child_link)],
                                                                       j.lower, j.upper));
    world->addMultiBodyConstraint(limits.back().get());
  }

  // mimic followers to their leaders
  for (const Follower& f : followers) {
    auto c = std::make_unique<btMultiBodyGearConstraint>(mb.get(), f.bl, mb.get(), dof_bl[static_cast<std::size_t>(f.dof)],
                                                         btVector3(0, 0, 0), btVector3(0, 0, 0),
                                                         btMatrix3x3::getIdentity(), btMatrix3x3::getIdentity());
    c->setGearRatio(-f.multiplier);
    c->setRelativePositionTarget(f.offset);
    c->setErp(kCouplingErp);
    c->setMaxAppliedImpulse(kCouplingMaxImpulse);
    c->finalizeMultiDof();
    world->addMultiBodyConstraint(c.get());
    couplings.push_back(std::move(c));
  }

  // initial joint positions
  for (const auto& [name, q0] : hs.initial_q) {
    const int d = hand.dof_index(name);
    if (d < 0) throw std::invalid_argument("sim::World: hand.initial_q names no actuated joint: " + name);
    mb->setJointPos(dof_bl[static_cast<std::size_t>(d)], q0);
  }
  place_followers();

  // skin sensing axis: the pad's normal (declared, else where the fingertip moves when the
  // finger's last joint flexes at q = 0)
  for (const control::Finger& f : fingers) tip_axis_L.push_back(f.pad_normal_L);
}

}  // namespace dexphase::sim
