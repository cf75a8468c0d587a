#include "dexphase/sim/bullet_globals.hpp"

#include <BulletCollision/BroadphaseCollision/btDbvtBroadphase.h>
#include <BulletCollision/CollisionDispatch/btCollisionObject.h>
#include <BulletCollision/CollisionDispatch/btManifoldResult.h>
#include <BulletCollision/NarrowPhaseCollision/btPersistentManifold.h>

#include <algorithm>
#include <mutex>
#include <stdexcept>
#include <string>

namespace dexphase::sim {
namespace {

// only bodies that declare a soft contact contribute damping
btScalar combined_contact_damping(const btCollisionObject* a, const btCollisionObject* b) {
  btScalar d = 0;
  if (a->getCollisionFlags() & btCollisionObject::CF_HAS_CONTACT_STIFFNESS_DAMPING) d += a->getContactDamping();
  if (b->getCollisionFlags() & btCollisionObject::CF_HAS_CONTACT_STIFFNESS_DAMPING) d += b->getContactDamping();
  return d;
}

btScalar combined_restitution(const btCollisionObject* a, const btCollisionObject* b) {
  return std::max(a->getRestitution(), b->getRestitution());
}

void check(bool ok, const char* what) {
  if (!ok)
    throw std::logic_error(std::string("dexphase::sim: the process-global Bullet setting ") + what +
                           " was changed outside ensure_bullet_globals(); every world in the process shares it");
}

}  // namespace

BulletGlobals bullet_globals() { return BulletGlobals{}; }

void ensure_bullet_globals() {
  static std::once_flag once;
  const BulletGlobals g;
  std::call_once(once, [&] {
    gContactBreakingThreshold = g.contact_breaking_threshold_m;
    gDbvtMargin = g.dbvt_margin_m;
    gCalculateCombinedContactDampingCallback = &combined_contact_damping;
    gCalculateCombinedRestitutionCallback = &combined_restitution;
  });
  check(gContactBreakingThreshold == g.contact_breaking_threshold_m, "gContactBreakingThreshold");
  check(gDbvtMargin == g.dbvt_margin_m, "gDbvtMargin");
  check(gCalculateCombinedContactDampingCallback == &combined_contact_damping,
        "gCalculateCombinedContactDampingCallback");
  check(gCalculateCombinedRestitutionCallback == &combined_restitution, "gCalculateCombinedRestitutionCallback");
}

}  // namespace dexphase::sim
