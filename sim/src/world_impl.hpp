// The implementation of sim::World, shared by its files: world.cpp (building the Bullet
// world and its environment, stepping, the public API), hand_builder.cpp (the hand's
// multibody from the HandModel) and contacts.cpp (Bullet's contacts -> ground truth and
// sensor inputs). Not a public header.
#pragma once

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btCollisionShape.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyGearConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "dexphase/sim/world.hpp"
#include "joint_servo.hpp"

namespace dexphase::sim {

namespace detail {

// user indices on every collision object: 1 = kind, 2 = index, 3 = finger (hand links)
inline void tag(btCollisionObject& o, BodyRef::Kind kind, int index, int finger = -1) {
  o.setUserIndex(static_cast<int>(kind));
  o.setUserIndex2(index);
  o.setUserIndex3(finger);
}

// the hand's own links collide only with links of other fingers: a finger's links touch
// each other and the palm at their joints by construction
struct HandPairFilter : btOverlapFilterCallback {
  bool needBroadphaseCollision(btBroadphaseProxy* p0, btBroadphaseProxy* p1) const override {
    const bool groups = (p0->m_collisionFilterGroup & p1->m_collisionFilterMask) != 0 &&
                        (p1->m_collisionFilterGroup & p0->m_collisionFilterMask) != 0;
    if (!groups) return false;
    const auto* a = static_cast<const btCollisionObject*>(p0->m_clientObject);
    const auto* b = static_cast<const btCollisionObject*>(p1->m_clientObject);
    constexpr int kHand = static_cast<int>(BodyRef::Kind::kHandLink);
    if (a->getUserIndex() == kHand && b->getUserIndex() == kHand) {
      const int fa = a->getUserIndex3(), fb = b->getUserIndex3();
      return fa >= 0 && fb >= 0 && fa != fb;
    }
    return true;
  }
};

// one Bullet shape for a primitive; sizes as in control::Shape (full box sides), a mesh
// from its hull (`mesh`); throws std::invalid_argument naming `what` for a bad size
std::unique_ptr<btCollisionShape> make_primitive(control::Shape::Type type, const Eigen::Vector3d& size,
                                                 const std::string& what, const control::ConvexMesh* mesh = nullptr);

}  // namespace detail

struct World::Impl {
  control::SceneSpec scene;
  control::HandModel hand;
  Eigen::Isometry3d X_WB = Eigen::Isometry3d::Identity();
  double dt = 0.0;
  int substeps = 1;
  int skin_per_tick = 1;
  std::uint64_t n_sub = 0;
  std::uint64_t n_ticks = 0;

  // Bullet, in construction order (destroyed in reverse)
  std::unique_ptr<btDefaultCollisionConfiguration> config;
  std::unique_ptr<btCollisionDispatcher> dispatcher;
  std::unique_ptr<btDbvtBroadphase> broadphase;
  std::unique_ptr<btMultiBodyConstraintSolver> solver;
  std::unique_ptr<btMultiBodyDynamicsWorld> world;
  detail::HandPairFilter filter;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::vector<std::unique_ptr<btMultiBodyGearConstraint>> couplings;  // one per mimic follower
  std::vector<std::unique_ptr<btRigidBody>> objects;
  std::vector<std::unique_ptr<btRigidBody>> obstacles;
  std::unique_ptr<btRigidBody> table;

  // the hand: HandModel link -> Bullet link (-1: base); Bullet link frame P in L
  std::vector<int> link_bl;
  std::vector<int> bl_link;  // Bullet link -> HandModel link
  std::vector<int> dof_bl;   // HandModel dof -> Bullet link (its leader joint's child)
  // a mimic follower's own Bullet joint: q = multiplier * q[dof] + offset
  struct Follower {
    int bl = -1;
    int dof = -1;
    double multiplier = 1.0, offset = 0.0;
  };
  std::vector<Follower> followers;
  std::vector<Eigen::Isometry3d> X_LP;
  std::vector<int> link_finger;  // HandModel link -> finger, -1 for none (palm)
  std::vector<int> tip_finger;   // HandModel link -> finger whose tip it is, -1 otherwise
  std::vector<Eigen::Vector3d> tip_axis_L;  // per finger: skin sensing axis in the tip link frame
  std::unique_ptr<detail::JointServo> servo;

  // per substep state
  btAlignedObjectArray<btQuaternion> w2l;  // world-to-local rotation, [0] base, [i+1] Bullet link i
  btAlignedObjectArray<btVector3> com_W;   // link CoM in W
  btAlignedObjectArray<btVector3> omega_L, vel_L;  // link velocities in the link's own frame
  Eigen::VectorXd q_now, qd_now, tau_applied, tau_total;
  std::vector<TipInput> tip_inputs;
  std::vector<Eigen::Vector3d> tip_force_W;
  std::vector<double> tip_best_force;
  std::vector<int> disturbance_object;
  std::vector<char> impulse_done;
  std::vector<int> kinematic;  // obstacle indices that follow waypoints

  GroundTruth gt;
  std::unique_ptr<Sensors> sensors;
  control::SensorFrame frame;

  // scratch for Jacobians (tests)
  mutable btAlignedObjectArray<btScalar> scratch_r;
  mutable btAlignedObjectArray<btVector3> scratch_v;
  mutable btAlignedObjectArray<btMatrix3x3> scratch_m;

  ~Impl() {
    if (!world) return;
    for (auto& c : limits) world->removeMultiBodyConstraint(c.get());
    for (auto& c : couplings) world->removeMultiBodyConstraint(c.get());
    for (auto& c : colliders) world->removeCollisionObject(c.get());
    if (mb) world->removeMultiBody(mb.get());
    for (auto& b : objects) world->removeRigidBody(b.get());
    for (auto& b : obstacles) world->removeRigidBody(b.get());
    if (table) world->removeRigidBody(table.get());
  }

  btCollisionShape* own(std::unique_ptr<btCollisionShape> s) {
    shapes.push_back(std::move(s));
    return shapes.back().get();
  }

  void build_bullet();
  void build_hand();
  btCollisionShape* link_shape(int link);
  void place_followers();  // followers' positions and velocities from their leaders'
  void build_environment();
  void refresh_kinematics();
  Eigen::Vector3d point_velocity(int bl, const btVector3& p_W) const;
  Eigen::Vector3d body_point_velocity(const btCollisionObject* o, const btVector3& p_W) const;
  Eigen::Isometry3d link_X_W(int link) const;
  const control::TextureSpec& texture_of(const BodyRef& r) const;
  void move_kinematic(double t);
  void apply_disturbances(double t0);
  control::WorldTriggers triggers;  // phase-relative starts, from the commands' marks
  double time_now() const { return static_cast<double>(n_sub) * dt; }
  void apply_joint_law(const control::HandCommand& cmd);
  void after_substep(int s);
  void process_contacts();
  void finish_tick();
};

}  // namespace dexphase::sim
