#include "dexphase/sim/world.hpp"

#include <BulletCollision/CollisionShapes/btBoxShape.h>
#include <BulletCollision/CollisionShapes/btCapsuleShape.h>
#include <BulletCollision/CollisionShapes/btCylinderShape.h>
#include <BulletCollision/CollisionShapes/btSphereShape.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include "bullet_convert.hpp"
#include "dexphase/control/model/obstacle_motion.hpp"
#include "dexphase/sim/bullet_globals.hpp"
#include "world_impl.hpp"

namespace dexphase::sim {

using detail::from_bt;
using detail::make_primitive;
using detail::tag;
using detail::to_bt;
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

std::string shape_error(const std::string& what, const char* why) {
  return "sim::World: " + what + ": " + why;
}

void set_surface(btCollisionObject& o, double friction, const std::optional<control::ContactSpec>& contact) {
  o.setFriction(friction);
  o.setRestitution(0.0);
  if (contact) o.setContactStiffnessAndDamping(contact->stiffness, contact->damping);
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

namespace detail {

std::unique_ptr<btCollisionShape> make_primitive(Shape::Type type, const Eigen::Vector3d& size, const std::string& what,
                                                 const control::ConvexMesh* mesh) {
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
    case Shape::Type::kMesh:
      if (mesh == nullptr || mesh->vertices.size() < 4)
        throw std::invalid_argument(shape_error(what, "a mesh shape needs its convex hull"));
      return make_convex_hull(*mesh);
  }
  throw std::invalid_argument(shape_error(what, "unknown shape type"));
}

}  // namespace detail

// Contact manifolds (and collision algorithms) in Bullet's pools: at most one per pair of
// collision shapes (a compound's children each count), and no more than 512, past which
// Bullet takes memory from the heap (sim_alloc_test holds the tick path of the shipped
// scenes free of it). Bullet zeroes its pools at construction: 4096 each by default, a
// fifth of a run's set-up and most of a forked suite case's page faults.
constexpr int kManifoldPoolMax = 512;
constexpr int kManifoldPoolMin = 64;

int manifold_pool_size(const control::SceneSpec& scene, const control::HandModel& hand) {
  long shapes = 1 + static_cast<long>(scene.objects.size() + scene.obstacles.size());  // and the table
  for (const control::Link& l : hand.links()) shapes += static_cast<long>(l.collisions.size());
  const long pairs = shapes * (shapes - 1) / 2;
  return static_cast<int>(std::clamp<long>(pairs, kManifoldPoolMin, kManifoldPoolMax));
}

void World::Impl::build_bullet() {
  btDefaultCollisionConstructionInfo pools;
  pools.m_defaultMaxPersistentManifoldPoolSize = manifold_pool_size(scene, hand);
  pools.m_defaultMaxCollisionAlgorithmPoolSize = pools.m_defaultMaxPersistentManifoldPoolSize;
  config = std::make_unique<btDefaultCollisionConfiguration>(pools);
  dispatcher = std::make_unique<btCollisionDispatcher>(config.get());
  broadphase = std::make_unique<btDbvtBroadphase>();
  solver = std::make_unique<btMultiBodyConstraintSolver>();
  world = std::make_unique<btMultiBodyDynamicsWorld>(dispatcher.get(), broadphase.get(), solver.get(), config.get());
  world->getPairCache()->setOverlapFilterCallback(&filter);
  world->setGravity(to_bt(scene.physics.gravity));
  btContactSolverInfo& info = world->getSolverInfo();
  info.m_numIterations = scene.physics.solver_iterations;
  info.m_solverMode |= SOLVER_USE_2_FRICTION_DIRECTIONS;
  info.m_leastSquaresResidualThreshold = scene.physics.solver_residual;
}

void World::Impl::build_environment() {
  // objects
  for (std::size_t i = 0; i < scene.objects.size(); ++i) {
    const control::ObjectSpec& o = scene.objects[i];
    if (!(o.mass > 0.0)) throw std::invalid_argument("sim::World: object " + o.name + ": mass must be positive");
    btCollisionShape* shape = own(make_primitive(o.shape.type, o.shape.size_m, "object " + o.name));
    btVector3 inertia(0, 0, 0);
    shape->calculateLocalInertia(o.mass, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(o.mass, nullptr, shape, inertia);
    info.m_startWorldTransform = to_bt(o.pose.isometry());
    auto body = std::make_unique<btRigidBody>(info);
    tag(*body, BodyRef::Kind::kObject, static_cast<int>(i));
    set_surface(*body, o.friction, o.contact);
    body->setRestitution(o.restitution);
    body->setSpinningFriction(o.spinning_friction);
    body->setRollingFriction(o.rolling_friction);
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
    btCollisionShape* shape = own(make_primitive(Shape::Type::kBox, t.size, "table"));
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

void World::Impl::move_kinematic(double t) {
  for (int i : kinematic) {
    // the pose the controller's geometry uses too; Bullet derives the body's velocity
    // from the previous pose when it steps
    obstacles[static_cast<std::size_t>(i)]->setWorldTransform(
        to_bt(control::obstacle_pose_W(scene.obstacles[static_cast<std::size_t>(i)],
                                       triggers.obstacle_local_s(static_cast<std::size_t>(i), t))));
  }
}

void World::Impl::apply_disturbances(double t0) {
  const double tm = t0 + 0.5 * dt;
  for (std::size_t i = 0; i < scene.disturbances.size(); ++i) {
    const control::DisturbanceSpec& d = scene.disturbances[i];
    btRigidBody& b = *objects[static_cast<std::size_t>(disturbance_object[i])];
    const btVector3 r_W = b.getWorldTransform().getBasis() * to_bt(d.point);
    const double start = triggers.disturbance_start_s(i);  // t, or its anchor's time + after_s (inf before)
    switch (d.type) {
      case control::DisturbanceSpec::Type::kImpulse:
        // in the first substep that ends after t
        if (!impulse_done[i] && start < t0 + dt) {
          b.applyImpulse(to_bt(d.impulse), r_W);
          impulse_done[i] = 1;
        }
        break;
      case control::DisturbanceSpec::Type::kForceProfile:
        // half sine over [t, t + duration], peak force_n at the middle (midpoint rule)
        if (d.duration > 0.0 && tm >= start && tm < start + d.duration) {
          const double s = std::sin(std::numbers::pi * (tm - start) / d.duration);
          b.applyForce(to_bt(Eigen::Vector3d(s * d.force)), r_W);
        }
        break;
      case control::DisturbanceSpec::Type::kPull:
        // constant over [t, t + duration]; for ever from t when duration <= 0
        if (tm >= start && (d.duration <= 0.0 || tm < start + d.duration)) b.applyForce(to_bt(d.force), r_W);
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

World::World(const control::SceneSpec& scene, const control::HandModel& hand) : impl_(std::make_unique<Impl>()) {
  ensure_bullet_globals();
  Impl& m = *impl_;
  m.scene = scene;
  m.hand = hand;
  m.X_WB = scene.hand.base.isometry();
  m.triggers = control::WorldTriggers(scene);
  m.substeps = whole_ratio(scene.physics.rate_hz, scene.task.control_rate_hz, "physics.rate_hz",
                           "task.control_rate_hz");
  m.skin_per_tick = whole_ratio(scene.sensors.skin_accel_rate_hz, scene.task.control_rate_hz,
                                "sensors.skin_accel.rate_hz", "task.control_rate_hz");
  m.dt = 1.0 / scene.physics.rate_hz;
  if (scene.physics.solver_iterations < 1)
    throw std::invalid_argument("sim::World: physics.solver_iterations must be at least 1");
  if (!(scene.physics.solver_residual >= 0.0 && scene.physics.solver_residual <= 1.0))
    throw std::invalid_argument("sim::World: physics.solver_residual must be in [0, 1]");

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
  m.triggers.note(cmd.marks, m.time_now());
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

void World::note_marks(std::uint64_t marks) { impl_->triggers.note(marks, impl_->time_now()); }
const control::WorldTriggers& World::triggers() const { return impl_->triggers; }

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
  m.place_followers();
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
    // a follower moves at multiplier times its leader's rate
    for (const Impl::Follower& f : m.followers)
      J(r, f.dof) += f.multiplier * jac[static_cast<std::size_t>(6 + m.mb->getLink(f.bl).m_dofOffset)];
  }
  return J;
}

Eigen::Vector3d World::skin_axis_L(int finger) const { return impl_->tip_axis_L[static_cast<std::size_t>(finger)]; }

btMultiBodyDynamicsWorld& World::bullet_world() { return *impl_->world; }
btMultiBody& World::bullet_hand() { return *impl_->mb; }
int World::bullet_link(int model_link) const { return impl_->link_bl[static_cast<std::size_t>(model_link)]; }

}  // namespace dexphase::sim

