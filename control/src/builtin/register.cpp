// The one list of dexphase's built-in plugin types: each entry is a file of types and its
// registration function, defined in that file. A new file of types adds one line here.
// Registering a type name twice throws (Registry::add_*).
#include "builtin/builtins.hpp"

// The order is the order of `dexphase check --list-types` within a kind.
#define DEXPHASE_BUILTIN_FILES(X)                                                              \
  X(register_features)              /* features/features.cpp */                                \
  X(register_laws)                  /* laws/joint_laws.cpp */                                  \
  X(register_trajectories)          /* trajectories/joint_trajectories.cpp */                  \
  X(register_actions)               /* actions/joint_actions.cpp: alert and startup actions */ \
  X(register_constraints)           /* constraints/constraints.cpp */                          \
  X(register_cartesian_laws)        /* laws/cartesian_impedance.cpp */                         \
  X(register_force_laws)            /* laws/force.cpp */                                       \
  X(register_object_laws)           /* laws/object_impedance.cpp */                            \
  X(register_cartesian_trajectories) /* trajectories/cartesian_trajectories.cpp */             \
  X(register_cartesian_actions)     /* actions/cartesian_actions.cpp */                        \
  X(register_contact_features)      /* features/contact_features.cpp */                        \
  X(register_geometry)              /* constraints/clearance.cpp: link_clearance */            \
  X(register_energy_features)       /* features/energy_features.cpp */                         \
  X(register_grasp_features)        /* features/grasp_features.cpp */                          \
  X(register_observer_features)     /* features/observer_features.cpp: torque_residual */      \
  X(register_contact_constraints)   /* constraints/contact_constraints.cpp */

namespace dexphase::control::builtin {

#define DEXPHASE_DECLARE(fn) void fn(Registry& r);
DEXPHASE_BUILTIN_FILES(DEXPHASE_DECLARE)
#undef DEXPHASE_DECLARE

void register_all(Registry& r) {
#define DEXPHASE_CALL(fn) fn(r);
  DEXPHASE_BUILTIN_FILES(DEXPHASE_CALL)
#undef DEXPHASE_CALL
}

}  // namespace dexphase::control::builtin
