// The one list of dexphase's built-in plugin types: a new file of types adds its
// registration function here (and its declaration in builtins.hpp). Registering a type
// name twice throws (Registry::add_*).
#include "builtin/builtins.hpp"

namespace dexphase::control::builtin {

void register_all(Registry& r) {
  register_features(r);
  register_laws(r);
  register_trajectories(r);
  register_actions(r);
  register_constraints(r);
  register_cartesian_laws(r);
  register_force_laws(r);
  register_object_laws(r);
  register_cartesian_trajectories(r);
  register_cartesian_actions(r);
  register_contact_features(r);
  register_geometry(r);
  register_energy_features(r);
  register_grasp_features(r);
  register_contact_constraints(r);
}

}  // namespace dexphase::control::builtin
