// Process-global Bullet settings, set in this one place.
//
// Bullet keeps a few settings in global variables that every world in the process shares.
// dexphase sets them once, to fixed values, before the first world is built; every
// `World` constructor calls `ensure_bullet_globals()`, so two worlds in one process see
// the same settings and cannot change each other's physics.
//
//   gContactBreakingThreshold   0.005 m   (Bullet: 0.02 m) contact points are dropped from
//                                         a manifold beyond this separation
//   gDbvtMargin                 0.005 m   (Bullet: 0.05 m) broadphase AABB inflation; with
//                                         Bullet's defaults 20 obstacles near the hand
//                                         double the step cost (FIELD-NOTES)
//   gCalculateCombinedContactDampingCallback
//                               damping of a soft contact = the sum of the dampings of the
//                               bodies that set `contact` (Bullet adds its default 0.1 N s/m
//                               of a rigid partner too)
//   gCalculateCombinedRestitutionCallback
//                               max of the two restitutions (Bullet: the product), so that an
//                               object's restitution holds against the rigid table, hand
//                               and obstacles, which have restitution 0
//
// Friction, spinning and rolling friction and contact stiffness keep Bullet's rules:
// friction f0*f1, spinning s0*f1 + s1*f0, stiffness in series k0*k1/(k0+k1).
// docs/simulation.md lists the same settings.
#pragma once

namespace dexphase::sim {

struct BulletGlobals {
  double contact_breaking_threshold_m = 0.005;
  double dbvt_margin_m = 0.005;
};

// The values dexphase sets.
BulletGlobals bullet_globals();

// Set the process-global Bullet settings the first time it is called (thread-safe), and
// on every call check that nobody has changed them since. Throws std::logic_error when
// a global no longer holds dexphase's value (something else in the process wrote it).
void ensure_bullet_globals();

}  // namespace dexphase::sim
