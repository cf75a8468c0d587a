#include "dexphase/sim/world.hpp"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionDispatcher.h>
#include <BulletCollision/CollisionDispatch/btDefaultCollisionConfiguration.h>
#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCompoundShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>
#include <BulletDynamics/Dynamics/btRigidBody.h>
#include <BulletDynamics/Featherstone/btMultiBody.h>
#include <BulletDynamics/Featherstone/btMultiBodyConstraintSolver.h>
#include <BulletDynamics/Featherstone/btMultiBodyDynamicsWorld.h>
#include <BulletDynamics/Featherstone/btMultiBodyJointLimitConstraint.h>
#include <BulletDynamics/Featherstone/btMultiBodyLinkCollider.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>

#include "bullet_convert.hpp"
#include "dexphase/control/model/obstacle_motion.hpp"
#include "dexphase/sim/bullet_globals.hpp"
#include "joint_servo.hpp"

namespace dexphase::sim {

using detail::from_bt;
using detail::to_bt;
using control::JointType;
using control::Shape;

const char* to_string(BodyRef::Kind k) {
  switch (k) {
    case BodyRef::Kind::kNone: return "none";
    case BodyRef::Kind::kHandLink: return "hand_link";
    case BodyRef::Kind::kObject: return "object";
    case BodyRef::Kind::kObstacle: return "obstacle";
    case BodyRef::Kind::kTable: return "table";
  }
  return "?";
}

namespace {

// user indices on every collision object: 1 = kind, 2 = index, 3 = finger (hand links)
void tag(btCollisionObject& o, BodyRef::Kind kind, int index, int finger = -1) {
  o.setUserIndex(static_cast<int>(kind));
  o.setUserIndex2(index);
  o.setUserIndex3(finger);
}

BodyRef ref_of(const btCollisionObject* o) {
  return BodyRef{static_cast<BodyRef::Kind>(o->getUserIndex()), o->getUserIndex2()};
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

std::string shape_error(const std::string& what, const char* why) {
  return "sim::World: " + what + ": " + why;
}

// one Bullet shape for a primitive; sizes as in control::Shape (full box sides)
std::unique_ptr<btCollisionShape> make_primitive(Shape::Type type, const Eigen::Vector3d& size, const std::string& what) {
  switch (type) {
    case Shape::Type::kBox:
      if (!(size.minCoeff() > 0.0)) throw std::invalid_argument(shape_error(what, "box sides must be positive"));
      return std::make_unique<btBoxShape>(to_bt(Eigen::Vector3d(0.5 * size)));
    case Shape::Type::kCylinder:
      if (!(size[0] > 0.0 && size[1] > 0.0))
        throw std::invalid_argument(shape_error(what, "cylinder radius and length must be positive"));
      return std::make_unique<btCylinderShapeZ>(btVector3(size[0], size[0], 0.5 * size[1]));
    case Shape::Type::kSphere:
      if (!(size[0] > 0.0)) throw std::invalid_argument(shape_error(what, "sphere radius must be positive"));
      return std::make_unique<btSphereShape>(size[0]);
    case Shape::Type::kCapsule:
      if (!(size[0] > 0.0 && size[1] >= 0.0))
        throw std::invalid_argument(shape_error(what, "capsule radius must be positive, length not negative"));
      return std::make_unique<btCapsuleShapeZ>(size[0], size[1]);
  }
  throw std::invalid_argument(shape_error(what, "unknown shape type"));
}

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

void set_surface(btCollisionObject& o, double friction, const std::optional<control::ContactSpec>& contact) {
  o.setFriction(friction);
  o.setRestitution(0.0);
  if (contact) o.setContactStiffnessAndDamping(contact->stiffness_n_per_m, contact->damping_n_s_per_m);
}

// whole multiple check: ratio of two rates
int whole_ratio(double fast_hz, double slow_hz, const char* fast_name, const char* slow_name) {
  if (!(fast_hz > 0.0) || !(slow_hz > 0.0))
    throw std::invalid_argument(std::string("sim::World: ") + fast_name + " and " + slow_name + " must be positive");
  const double r = fast_hz / slow_hz;
  const double n = std::round(r);
  if (n < 1.0 || std::abs(r - n) > 1e-9 * r)
    throw std::invalid_argument(std::string("sim::World: ") + fast_name + " (" + std::to_string(fast_hz) +
                                " Hz) must be a whole multiple of " + slow_name + " (" + std::to_string(slow_hz) +
                                " Hz)");
  return static_cast<int>(n);
}

}  // namespace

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
  HandPairFilter filter;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::unique_ptr<btMultiBody> mb;
  std::vector<std::unique_ptr<btMultiBodyLinkCollider>> colliders;
  std::vector<std::unique_ptr<btMultiBodyJointLimitConstraint>> limits;
  std::vector<std::unique_ptr<btRigidBody>> objects;
  std::vector<std::unique_ptr<btRigidBody>> obstacles;
  std::unique_ptr<btRigidBody> table;

  // the hand: HandModel link -> Bullet link (-1: base); Bullet link frame P in L
  std::vector<int> link_bl;
  std::vector<int> bl_link;  // Bullet link -> HandModel link
  std::vector<int> dof_bl;   // HandModel dof -> Bullet link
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
  void build_environment();
  void refresh_kinematics();
  Eigen::Vector3d point_velocity(int bl, const btVector3& p_W) const;
  Eigen::Vector3d body_point_velocity(const btCollisionObject* o, const btVector3& p_W) const;
  Eigen::Isometry3d link_X_W(int link) const;
  const control::TextureSpec& texture_of(const BodyRef& r) const;
  void move_kinematic(double t);
  void apply_disturbances(double t0);
  void apply_joint_law(const control::HandCommand& cmd);
  void after_substep(int s);
  void process_contacts();
  void finish_tick();
};

void World::Impl::build_bullet() {
  config = std::make_unique<btDefaultCollisionConfiguration>();
  dispatcher = std::make_unique<btCollisionDispatcher>(config.get());
  broadphase = std::make_unique<btDbvtBroadphase>();
  solver = std::make_unique<btMultiBodyConstraintSolver>();
  world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), config.get());
  world->getPairCache()->setOverlapFilterCallback(&filter);
  world->setGravity(to_bt(scene.physics.gravity_m_per_s2));
  btContactSolverInfo& info = world->getSolverInfo();
  info.m_numIterations = scene.physics.solver_iterations;
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  info.m_leastSquaresResidualThreshold = 1e-10;
}

btCollisionShape* World::Impl::link_shape(int link) {
  const control::Link& L = hand.links()[static_cast<std::size_t>(link)];
  if (L.collisions.empty()) return nullptr;
  const Eigen::Isometry3d P_L = X_LP[static_cast<std::size_t>(link)].inverse();
  const std::string what = "hand link " + L.name;
  if (L.collisions.size() == 1) {
    const Eigen::Isometry3d X_PS = P_L * L.collisions[0].X_LS;
    if (X_PS.isApprox(Eigen::Isometry3d::Identity(), 1e-14))
      return own(make_primitive(L.collisions[0].type, L.collisions[0].size, what));
  }
  auto compound = std::make_unique<btCompoundShape>(false, static_cast<int>(L.collisions.size()));
  for (const Shape& s : L.collisions) {
    btCollisionShape* child = own(make_primitive(s.type, s.size, what));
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
    if (j.dof >= 0) dof_bl[static_cast<std::size_t>(j.dof)] = bl;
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
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    for (int l : fingers[f].links) link_finger[static_cast<std::size_t>(l)] = static_cast<int>(f);
    tip_finger[static_cast<std::size_t>(fingers[f].tip_link)] = static_cast<int>(f);
  }

  // colliders: the fingertips take the scene's fingertip surface; every hand link its friction
  const control::HandSpec& hs = scene.hand;
  for (std::size_t i = 0; i < nl; ++i) {
    btCollisionShape* shape = link_shape(static_cast<int>(i));
    if (!shape) continue;
    auto col = std::make_unique<btMultiBodyLinkCollider>(mb.get(), link_bl[i]);
    col->setCollisionShape(shape);
    tag(*col, BodyRef::Kind::kHandLink, static_cast<int>(i), link_finger[i]);
    col->setFriction(hs.fingertip_friction);
    col->setRestitution(0.0);
    if (tip_finger[i] >= 0) {
      col->setSpinningFriction(hs.fingertip_spinning_friction_m);
      if (hs.fingertip_contact)
        col->setContactStiffnessAndDamping(hs.fingertip_contact->stiffness_n_per_m,
                                           hs.fingertip_contact->damping_n_s_per_m);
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

  // joint limits
  for (const control::Joint& j : joints) {
    if (j.dof < 0 || !(j.lower < j.upper) || !std::isfinite(j.lower) || !std::isfinite(j.upper)) continue;
    limits.push_back(std::make_unique<btMultiBodyJointLimitConstraint>(mb.get(), link_bl[static_cast<std::size_t>(j.child_link)],
                                                                       j.lower, j.upper));
    world->addMultiBodyConstraint(limits.back().get());
  }

  // initial joint positions
  for (const auto& [name, q0] : hs.initial_q) {
    const int d = hand.dof_index(name);
    if (d < 0) throw std::invalid_argument("sim::World: hand.initial_q names no moving joint: " + name);
    mb->setJointPos(dof_bl[static_cast<std::size_t>(d)], q0);
  }

  // skin sensing axis: where the fingertip moves when the finger's last joint flexes (q = 0)
  std::vector<Eigen::Isometry3d> X_BL;
  hand.forward_kinematics(Eigen::VectorXd::Zero(hand.dof()), X_BL);
  Eigen::Matrix<double, 3, Eigen::Dynamic> J;
  for (const control::Finger& f : fingers) {
    hand.point_jacobian(X_BL, f.tip_link, f.p_tip_L, J);
    Eigen::Vector3d axis = X_BL[static_cast<std::size_t>(f.tip_link)].linear().transpose() * J.col(f.dofs.back());
    if (axis.norm() < 1e-12) axis = -Eigen::Vector3d::UnitZ();
    tip_axis_L.push_back(axis.normalized());
  }
}

void World::Impl::build_environment() {
  // objects
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const control::ObjectSpec& o = scene.objects[i];
    if (!(o.mass_kg > 0.0)) throw std::invalid_argument("sim::World: object " + o.name + ": mass must be positive");
    btCollisionShape* shape = own(make_primitive(o.shape.type, o.shape.size_m, "object " + o.name));
    btVector3 inertia(0, 0, 0);
    shape->calculateLocalInertia(o.mass_kg, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(o.mass_kg, nullptr, shape, inertia);
    info.m_startWorldTransform = to_bt(o.pose.isometry());
    auto body = std::make_unique<btRigidBody>(info);
    tag(*body, BodyRef::Kind::kObject, static_cast<int>(i));
    set_surface(*body, o.friction, o.contact);
    body->setRestitution(o.restitution);
    body->setSpinningFriction(o.spinning_friction_m);
    body->setRollingFriction(o.rolling_friction_m);
    world->addRigidBody(body.get(), btBroadphaseProxy::DefaultFilter, btBroadphaseProxy::AllFilter);
    body->setActivationState(DISABLE_DEACTIVATION);
    objects.push_back(std::move(body));
  }
  // obstacles: static, or kinematic along their waypoints
  for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
    const control::ObstacleSpec& o = scene.obstacles[i];
    btCollisionShape* shape = own(make_primitive(o.shape.type, o.shape.size_m, "obstacle " + o.name));
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape);
    const bool moving = !o.waypoints.empty();
    info.m_startWorldTransform = to_bt(control::obstacle_pose_W(o, 0.0));
    auto body = std::make_unique<btRigidBody>(info);
    tag(*body, BodyRef::Kind::kObstacle, static_cast<int>(i));
    set_surface(*body, o.friction, o.contact);
    if (moving) {
      body->setCollisionFlags((body->getCollisionFlags() & ~btCollisionObject::CF_STATIC_OBJECT) |
                              btCollisionObject::CF_KINEMATIC_OBJECT);
      kinematic.push_back(static_cast<int>(i));
    }
    world->addRigidBody(body.get(), btBroadphaseProxy::StaticFilter,
                        btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
    if (moving) body->setActivationState(DISABLE_DEACTIVATION);
    obstacles.push_back(std::move(body));
  }
  // the table: a box whose top face is at table.height
  if (scene.table.present) {
    const control::TableSpec& t = scene.table;
    btCollisionShape* shape = own(make_primitive(Shape::Type::kBox, t.size_m, "table"));
    btRigidBody::btRigidBodyConstructionInfo info(0.0, nullptr, shape);
    info.m_startWorldTransform = to_bt(control::table_pose_W(t));
    table = std::make_unique<btRigidBody>(info);
    tag(*table, BodyRef::Kind::kTable, 0);
    set_surface(*table, t.friction, t.contact);
    world->addRigidBody(table.get(), btBroadphaseProxy::StaticFilter,
                        btBroadphaseProxy::AllFilter ^ btBroadphaseProxy::StaticFilter);
  }
  // disturbances name their objects
  for (const control::DisturbanceSpec& d : scene.disturbances) {
    int idx = -1;
    for (std::size_t i = 0; i < scene.objects.size(); ++i)
      if (scene.objects[i].name == d.object) idx = static_cast<int>(i);
    if (idx < 0)
      throw std::invalid_argument("sim::World: disturbance " + d.name + " names no object: " + d.object);
    disturbance_object.push_back(idx);
  }
  impulse_done.assign(scene.disturbances.size(), 0);
}

// link frames and velocities from Bullet's current joint state
void World::Impl::refresh_kinematics() {
  mb->forwardKinematics(w2l, com_W);
  mb->compTreeLinkVelocities(&omega_L[0], &vel_L[0]);
}

Eigen::Vector3d World::Impl::point_velocity(int bl, const btVector3& p_W) const {
  const auto k = bl + 1;
  const btQuaternion l2w = w2l[k].inverse();
  const btVector3 w = quatRotate(l2w, omega_L[k]);
  const btVector3 v = quatRotate(l2w, vel_L[k]) + w.cross(p_W - com_W[k]);
  return from_bt(v);
}

Eigen::Vector3d World::Impl::body_point_velocity(const btCollisionObject* o, const btVector3& p_W) const {
  if (const auto* col = btMultiBodyLinkCollider::upcast(o)) {
    if (col->m_multiBody == mb.get()) return point_velocity(col->m_link, p_W);
    return Eigen::Vector3d::Zero();
  }
  if (const auto* rb = btRigidBody::upcast(o))
    return from_bt(rb->getVelocityInLocalPoint(p_W - rb->getCenterOfMassPosition()));
  return Eigen::Vector3d::Zero();
}

Eigen::Isometry3d World::Impl::link_X_W(int link) const {
  const int bl = link_bl[static_cast<std::size_t>(link)];
  const auto k = bl + 1;
  Eigen::Isometry3d X_WP = Eigen::Isometry3d::Identity();
  X_WP.linear() = from_bt(w2l[k].inverse()).toRotationMatrix();
  X_WP.translation() = from_bt(com_W[k]);
  return X_WP * X_LP[static_cast<std::size_t>(link)].inverse();
}

const control::TextureSpec& World::Impl::texture_of(const BodyRef& r) const {
  static const control::TextureSpec kDefault{};
  if (r.kind == BodyRef::Kind::kObject) return scene.objects[static_cast<std::size_t>(r.index)].texture;
  if (r.kind == BodyRef::Kind::kTable) return scene.table.texture;
  return kDefault;
}

void World::Impl::move_kinematic(double t) {
  for (int i : kinematic) {
    // the pose the controller's geometry uses too; Bullet derives the body's velocity
    // from the previous pose when it steps
    obstacles[static_cast<std::size_t>(i)]->setWorldTransform(
        to_bt(control::obstacle_pose_W(scene.obstacles[static_cast<std::size_t>(i)], t)));
  }
}

void World::Impl::apply_disturbances(double t0) {
  const double tm = t0 + 0.5 * dt;
  for (std::size_t i = 0; i < scene.disturbances.size(); ++i) {
    const control::DisturbanceSpec& d = scene.disturbances[i];
    btRigidBody& b = *objects[static_cast<std::size_t>(disturbance_object[i])];
    const btVector3 r_W = b.getWorldTransform().getBasis() * to_bt(d.point_m);
    switch (d.type) {
      case control::DisturbanceSpec::Type::kImpulse:
        // in the first substep that ends after t
        if (!impulse_done[i] && d.t_s < t0 + dt) {
          b.applyImpulse(to_bt(d.impulse_n_s), r_W);
          impulse_done[i] = 1;
        }
        break;
      case control::DisturbanceSpec::Type::kForceProfile:
        // half sine over [t, t + duration], peak force_n at the middle (midpoint rule)
        if (d.duration_s > 0.0 && tm >= d.t_s && tm < d.t_s + d.duration_s) {
          const double s = std::sin(std::numbers::pi * (tm - d.t_s) / d.duration_s);
          b.applyForce(to_bt(Eigen::Vector3d(s * d.force_n)), r_W);
        }
        break;
      case control::DisturbanceSpec::Type::kPull:
        // constant over [t, t + duration]; for ever from t when duration <= 0
        if (tm >= d.t_s && (d.duration_s <= 0.0 || tm < d.t_s + d.duration_s)) b.applyForce(to_bt(d.force_n), r_W);
        break;
    }
  }
}

void World::Impl::apply_joint_law(const control::HandCommand& cmd) {
  for (int d = 0; d < hand.dof(); ++d) {
    const int bl = dof_bl[static_cast<std::size_t>(d)];
    q_now[d] = mb->getJointPos(bl);
    qd_now[d] = mb->getJointVel(bl);
  }
  servo->compute(q_now, qd_now, cmd, tau_applied, tau_total);
  for (int d = 0; d < hand.dof(); ++d) mb->addJointTorque(dof_bl[static_cast<std::size_t>(d)], tau_total[d]);
}

void World::Impl::process_contacts() {
  const std::size_t nf = hand.fingers().size();
  for (std::size_t f = 0; f < nf; ++f) {
    tip_force_W[f].setZero();
    tip_best_force[f] = -1.0;
    TipContact& tc = gt.tips[f];
    tc.touching = false;
    tc.other = BodyRef{};
    tc.normal_force_n = 0.0;
    tc.slip_speed_m_per_s = 0.0;
  }
  for (ObjectState& o : gt.objects) o.world_contact_force_W.setZero();
  gt.contacts.clear();
  gt.link_obstacle_distance_m.setConstant(GroundTruth::kNoContact);

  const double inv_dt = 1.0 / dt;
  const int nm = dispatcher->getNumManifolds();
  for (int m = 0; m < nm; ++m) {
    const btPersistentManifold* man = dispatcher->getManifoldByIndexInternal(m);
    const int np = man->getNumContacts();
    if (np == 0) continue;
    const btCollisionObject* oa = man->getBody0();
    const btCollisionObject* ob = man->getBody1();
    const BodyRef a = ref_of(oa), b = ref_of(ob);
    // link-obstacle distances, for the geometry checks
    int dist_link = -1, dist_col = -1;
    if (a.kind == BodyRef::Kind::kHandLink || b.kind == BodyRef::Kind::kHandLink) {
      const BodyRef& link = a.kind == BodyRef::Kind::kHandLink ? a : b;
      const BodyRef& other = a.kind == BodyRef::Kind::kHandLink ? b : a;
      if (other.kind == BodyRef::Kind::kObstacle) dist_col = other.index;
      if (other.kind == BodyRef::Kind::kTable) dist_col = gt.table_column();
      if (dist_col >= 0) dist_link = link.index;
    }
    const int tip_a = a.kind == BodyRef::Kind::kHandLink ? tip_finger[static_cast<std::size_t>(a.index)] : -1;
    const int tip_b = b.kind == BodyRef::Kind::kHandLink ? tip_finger[static_cast<std::size_t>(b.index)] : -1;
    const bool world_b = b.kind == BodyRef::Kind::kObstacle || b.kind == BodyRef::Kind::kTable;
    const bool world_a = a.kind == BodyRef::Kind::kObstacle || a.kind == BodyRef::Kind::kTable;
    for (int p = 0; p < np; ++p) {
      const btManifoldPoint& pt = man->getContactPoint(p);
      const double dist = pt.getDistance();
      if (dist_link >= 0) {
        double& d = gt.link_obstacle_distance_m(dist_link, dist_col);
        d = std::min(d, dist);
      }
      const double imp = pt.getAppliedImpulse();
      if (dist > 0.0 && imp <= 0.0) continue;
      // force on a (FIELD-NOTES): normal along m_normalWorldOnB, friction along the lateral directions
      const Eigen::Vector3d n = from_bt(pt.m_normalWorldOnB);
      const double fn = std::max(0.0, imp * inv_dt);
      const Eigen::Vector3d f_a =
          n * fn + from_bt(pt.m_lateralFrictionDir1 * pt.m_appliedImpulseLateral1 +
                           pt.m_lateralFrictionDir2 * pt.m_appliedImpulseLateral2) *
                       inv_dt;
      ContactPoint c;
      c.a = a;
      c.b = b;
      c.position_W = 0.5 * (from_bt(pt.getPositionWorldOnA()) + from_bt(pt.getPositionWorldOnB()));
      c.normal_W = n;
      c.force_on_a_W = f_a;
      c.normal_force_n = fn;
      c.distance_m = dist;
      gt.contacts.push_back(c);
      // fingertips: the whole force on the tip link; the strongest point names the contact
      for (int side = 0; side < 2; ++side) {
        const int f = side == 0 ? tip_a : tip_b;
        if (f < 0) continue;
        const auto fi = static_cast<std::size_t>(f);
        tip_force_W[fi] += side == 0 ? f_a : Eigen::Vector3d(-f_a);
        TipContact& tc = gt.tips[fi];
        tc.normal_force_n += fn;
        tc.touching = true;
        if (fn > tip_best_force[fi]) {
          tip_best_force[fi] = fn;
          tc.other = side == 0 ? b : a;
          tc.position_W = from_bt(side == 0 ? pt.getPositionWorldOnA() : pt.getPositionWorldOnB());
          tc.normal_W = side == 0 ? n : Eigen::Vector3d(-n);
          const Eigen::Vector3d rel = body_point_velocity(side == 0 ? oa : ob, to_bt(tc.position_W)) -
                                      body_point_velocity(side == 0 ? ob : oa, to_bt(tc.position_W));
          tc.slip_speed_m_per_s = (rel - tc.normal_W * tc.normal_W.dot(rel)).norm();
        }
      }
      // objects against the table and the obstacles
      if (a.kind == BodyRef::Kind::kObject && world_b)
        gt.objects[static_cast<std::size_t>(a.index)].world_contact_force_W += f_a;
      if (b.kind == BodyRef::Kind::kObject && world_a)
        gt.objects[static_cast<std::size_t>(b.index)].world_contact_force_W -= f_a;
    }
  }
}

void World::Impl::after_substep(int s) {
  for (int d = 0; d < hand.dof(); ++d) {
    const int bl = dof_bl[static_cast<std::size_t>(d)];
    gt.q[d] = mb->getJointPos(bl);
    gt.qd[d] = mb->getJointVel(bl);
  }
  refresh_kinematics();
  process_contacts();
  const auto& fingers = hand.fingers();
  for (std::size_t f = 0; f < fingers.size(); ++f) {
    const control::Finger& fg = fingers[f];
    const Eigen::Isometry3d X_WL = link_X_W(fg.tip_link);
    TipInput& in = tip_inputs[f];
    in.force_L = X_WL.linear().transpose() * tip_force_W[f];
    in.normal_force_n = gt.tips[f].normal_force_n;
    in.velocity_W = point_velocity(link_bl[static_cast<std::size_t>(fg.tip_link)], to_bt(Eigen::Vector3d(X_WL * fg.p_tip_L)));
    in.axis_W = X_WL.linear() * tip_axis_L[f];
    const TipContact& tc = gt.tips[f];
    in.slip_speed_m_per_s = tc.touching && tc.normal_force_n > 0.0 ? tc.slip_speed_m_per_s : 0.0;
    const control::TextureSpec& tex = texture_of(tc.other);
    in.texture_wavelength_m = tex.wavelength_m;
    in.texture_amplitude_m_per_s2 = tex.amplitude_m_per_s2;
  }
  sensors->substep(s, tip_inputs);

  // the substep's onsets
  SubstepTruth& st = gt.substeps[static_cast<std::size_t>(s)];
  st.t_s = static_cast<double>(n_sub) * dt;
  st.object_world_contact = false;
  st.link_world_contact = false;
  for (const ContactPoint& c : gt.contacts) {
    const auto fixed_body = [](const BodyRef& r) { return r.kind == BodyRef::Kind::kObstacle || r.kind == BodyRef::Kind::kTable; };
    if ((c.a.kind == BodyRef::Kind::kObject && fixed_body(c.b)) || (c.b.kind == BodyRef::Kind::kObject && fixed_body(c.a)))
      st.object_world_contact = true;
    if ((c.a.kind == BodyRef::Kind::kHandLink && fixed_body(c.b)) || (c.b.kind == BodyRef::Kind::kHandLink && fixed_body(c.a)))
      st.link_world_contact = true;
  }
  st.link_world_distance_m = gt.link_obstacle_distance_m.size() > 0 ? gt.link_obstacle_distance_m.minCoeff()
                                                                    : GroundTruth::kNoContact;
  st.max_slip_m_per_s = 0.0;
  for (const TipContact& tc : gt.tips)
    if (tc.touching) st.max_slip_m_per_s = std::max(st.max_slip_m_per_s, tc.slip_speed_m_per_s);
}

void World::Impl::finish_tick() {
  gt.t_s = static_cast<double>(n_sub) * dt;
  gt.tau = tau_applied;
  for (std::size_t i = 0; i < objects.size(); ++i) {
    ObjectState& o = gt.objects[i];
    const btRigidBody& b = *objects[i];
    o.X_WO = from_bt(b.getWorldTransform());
    o.v_W = from_bt(b.getLinearVelocity());
    o.omega_W = from_bt(b.getAngularVelocity());
  }
  for (std::size_t i = 0; i < obstacles.size(); ++i) gt.obstacles_X[i] = from_bt(obstacles[i]->getWorldTransform());
  const auto stamp = std::chrono::nanoseconds(std::llround(gt.t_s * 1e9));
  sensors->sample(gt.q, gt.qd, tau_applied, stamp, frame);
}

World::World(const control::SceneSpec& scene, const control::HandModel& hand) : impl_(std::make_unique<Impl>()) {
  ensure_bullet_globals();
  Impl& m = *impl_;
  m.scene = scene;
  m.hand = hand;
  m.X_WB = scene.hand.base.isometry();
  m.substeps = whole_ratio(scene.physics.physics_rate_hz, scene.task.control_rate_hz, "physics.rate_hz",
                           "task.control_rate_hz");
  m.skin_per_tick = whole_ratio(scene.sensors.skin_accel_rate_hz, scene.task.control_rate_hz,
                                "sensors.skin_accel.rate_hz", "task.control_rate_hz");
  m.dt = 1.0 / scene.physics.physics_rate_hz;
  if (scene.physics.solver_iterations < 1)
    throw std::invalid_argument("sim::World: physics.solver_iterations must be at least 1");

  m.build_bullet();
  m.build_hand();
  m.build_environment();

  const int nb = m.mb->getNumLinks() + 1;
  m.w2l.resize(nb);
  m.com_W.resize(nb);
  m.omega_L.resize(nb);
  m.vel_L.resize(nb);
  m.mb->forwardKinematics(m.w2l, m.com_W);
  m.mb->updateCollisionObjectWorldTransforms(m.w2l, m.com_W);
  m.refresh_kinematics();

  const int dof = hand.dof();
  const auto nf = hand.fingers().size();
  m.q_now.setZero(dof);
  m.qd_now.setZero(dof);
  m.tau_applied.setZero(dof);
  m.tau_total.setZero(dof);
  m.servo = std::make_unique<detail::JointServo>(m.hand, m.dt);
  m.tip_inputs.resize(nf);
  m.tip_force_W.assign(nf, Eigen::Vector3d::Zero());
  m.tip_best_force.assign(nf, -1.0);
  GroundTruth& gt = m.gt;
  gt.q.setZero(dof);
  gt.qd.setZero(dof);
  gt.tau.setZero(dof);
  gt.objects.resize(scene.objects.size());
  for (std::size_t i = 0; i < scene.objects.size(); ++i) gt.objects[i].name = scene.objects[i].name;
  gt.obstacles_X.resize(scene.obstacles.size());
  gt.tips.resize(nf);
  gt.link_obstacle_distance_m.setConstant(static_cast<Eigen::Index>(hand.links().size()),
                                          static_cast<Eigen::Index>(scene.obstacles.size() + 1),
                                          GroundTruth::kNoContact);
  gt.contacts.reserve(1024);
  gt.substeps.assign(static_cast<std::size_t>(m.substeps), SubstepTruth{});

  m.sensors = std::make_unique<Sensors>(scene.sensors, dof, static_cast<int>(nf), m.dt, m.substeps, m.skin_per_tick,
                                        scene.physics.seed);
  m.frame.resize(m.sensors->layout());
  // the first frame: the hand at rest at t = 0, before any step
  for (int d = 0; d < dof; ++d) {
    gt.q[d] = m.mb->getJointPos(m.dof_bl[static_cast<std::size_t>(d)]);
    gt.qd[d] = m.mb->getJointVel(m.dof_bl[static_cast<std::size_t>(d)]);
  }
  m.finish_tick();
}

World::~World() = default;

const control::SceneSpec& World::scene() const { return impl_->scene; }
const control::HandModel& World::hand() const { return impl_->hand; }
control::SensorLayout World::layout() const { return impl_->sensors->layout(); }
double World::physics_dt_s() const { return impl_->dt; }
double World::control_period_s() const { return impl_->dt * impl_->substeps; }
int World::substeps_per_tick() const { return impl_->substeps; }
Eigen::Isometry3d World::X_WB() const { return impl_->X_WB; }

void World::step(const control::HandCommand& cmd) {
  Impl& m = *impl_;
  const int dof = m.hand.dof();
  if (cmd.tau_ff.size() != dof || cmd.q_des.size() != dof || cmd.qd_des.size() != dof || cmd.kp.size() != dof ||
      cmd.kd.size() != dof)
    throw std::invalid_argument("sim::World::step: the command is not sized for the hand's dof");
  for (int d = 0; d < dof; ++d) m.q_now[d] = m.mb->getJointPos(m.dof_bl[static_cast<std::size_t>(d)]);
  m.servo->begin_period(m.q_now, cmd);
  for (int s = 0; s < m.substeps; ++s) {
    const double t0 = static_cast<double>(m.n_sub) * m.dt;
    m.move_kinematic(t0 + m.dt);
    m.apply_disturbances(t0);
    m.apply_joint_law(cmd);
    m.world->stepSimulation(m.dt, 0, m.dt);
    ++m.n_sub;
    m.after_substep(s);
  }
  ++m.n_ticks;
  m.finish_tick();
}

void World::bare_substep(const Eigen::VectorXd& tau) {
  Impl& m = *impl_;
  for (int d = 0; d < m.hand.dof(); ++d) {
    const int bl = m.dof_bl[static_cast<std::size_t>(d)];
    m.qd_now[d] = m.mb->getJointVel(bl);
    m.mb->addJointTorque(bl, tau[d]);
  }
  m.servo->note_applied(m.qd_now, tau);
  m.world->stepSimulation(m.dt, 0, m.dt);
  ++m.n_sub;
}

void World::bare_substep() { bare_substep(impl_->tau_total); }

double World::time_s() const { return static_cast<double>(impl_->n_sub) * impl_->dt; }
std::chrono::nanoseconds World::stamp() const { return std::chrono::nanoseconds(std::llround(time_s() * 1e9)); }
std::uint64_t World::substeps() const { return impl_->n_sub; }
std::uint64_t World::ticks() const { return impl_->n_ticks; }
const control::SensorFrame& World::frame() const { return impl_->frame; }
const GroundTruth& World::ground_truth() const { return impl_->gt; }
const Sensors& World::sensors() const { return *impl_->sensors; }

void World::set_joint_state(const Eigen::VectorXd& q, const Eigen::VectorXd& qd) {
  Impl& m = *impl_;
  if (q.size() != m.hand.dof() || qd.size() != m.hand.dof())
    throw std::invalid_argument("sim::World::set_joint_state: q and qd must have the hand's dof");
  for (int d = 0; d < m.hand.dof(); ++d) {
    const int bl = m.dof_bl[static_cast<std::size_t>(d)];
    m.mb->setJointPos(bl, q[d]);
    m.mb->setJointVel(bl, qd[d]);
    m.gt.q[d] = q[d];
    m.gt.qd[d] = qd[d];
  }
  m.mb->forwardKinematics(m.w2l, m.com_W);
  m.mb->updateCollisionObjectWorldTransforms(m.w2l, m.com_W);
  m.refresh_kinematics();
  m.servo->reset();
}

Eigen::MatrixXd World::joint_inertia(const Eigen::VectorXd& q) const { return impl_->servo->mass_matrix(q); }

Eigen::Isometry3d World::link_pose_W(int link) const { return impl_->link_X_W(link); }

Eigen::Vector3d World::link_point_velocity_W(int link, const Eigen::Vector3d& p_L) const {
  const Impl& m = *impl_;
  const Eigen::Vector3d p_W = m.link_X_W(link) * p_L;
  return m.point_velocity(m.link_bl[static_cast<std::size_t>(link)], to_bt(p_W));
}

Eigen::Matrix<double, 3, Eigen::Dynamic> World::link_point_jacobian_W(int link, const Eigen::Vector3d& p_L) const {
  const Impl& m = *impl_;
  const int dof = m.hand.dof();
  Eigen::Matrix<double, 3, Eigen::Dynamic> J = Eigen::Matrix<double, 3, Eigen::Dynamic>::Zero(3, dof);
  const int bl = m.link_bl[static_cast<std::size_t>(link)];
  if (bl < 0) return J;
  const btVector3 p_W = to_bt(Eigen::Vector3d(m.link_X_W(link) * p_L));
  std::vector<btScalar> jac(static_cast<std::size_t>(6 + m.mb->getNumDofs()));
  for (int r = 0; r < 3; ++r) {
    btVector3 axis(0, 0, 0);
    axis[r] = 1.0;
    m.mb->fillContactJacobianMultiDof(bl, p_W, axis, jac.data(), m.scratch_r, m.scratch_v, m.scratch_m);
    for (int d = 0; d < dof; ++d) {
      const int off = m.mb->getLink(m.dof_bl[static_cast<std::size_t>(d)]).m_dofOffset;
      J(r, d) = jac[static_cast<std::size_t>(6 + off)];
    }
  }
  return J;
}

Eigen::Vector3d World::skin_axis_L(int finger) const { return impl_->tip_axis_L[static_cast<std::size_t>(finger)]; }

btMultiBodyDynamicsWorld& World::bullet_world() { return *impl_->world; }
btMultiBody& World::bullet_hand() { return *impl_->mb; }
int World::bullet_link(int model_link) const { return impl_->link_bl[static_cast<std::size_t>(model_link)]; }

}  // namespace dexphase::sim
