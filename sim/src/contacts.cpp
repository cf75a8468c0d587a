// sim::World: Bullet's contacts after each substep -> the ground truth (contact points,
// fingertip contacts, object/world forces, link/obstacle distances, the substep's onsets)
// and the sensor models' inputs; and the ground truth and sensor frame of a finished tick.
#include <algorithm>
#include <chrono>
#include <cmath>

#include "bullet_convert.hpp"
#include "world_impl.hpp"

namespace dexphase::sim {

using detail::from_bt;
using detail::to_bt;

namespace {

BodyRef ref_of(const btCollisionObject* o) {
  return BodyRef{static_cast<BodyRef::Kind>(o->getUserIndex()), o->getUserIndex2()};
}

}  // namespace

const control::TextureSpec& World::Impl::texture_of(const BodyRef& r) const {
  static const control::TextureSpec kDefault{};
  if (r.kind == BodyRef::Kind::kObject) return scene.objects[static_cast<std::size_t>(r.index)].texture;
  if (r.kind == BodyRef::Kind::kTable) return scene.table.texture;
  return kDefault;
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
    in.texture_wavelength_m = tex.wavelength;
    in.texture_amplitude_m_per_s2 = tex.amplitude;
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

}  // namespace dexphase::sim
