// Internal: registration of dexphase's own plugin types, and helpers their factories share.
#pragma once

#include <string>

#include "dexphase/control/core/registry.hpp"

namespace dexphase::control::builtin {

void register_features(Registry& r);
void register_laws(Registry& r);         // control laws
void register_trajectories(Registry& r);
void register_actions(Registry& r);      // alert and startup actions
void register_constraints(Registry& r);
void register_cartesian(Registry& r);     // Cartesian, force and object laws, their trajectories, actions, features
void register_geometry(Registry& r);     // link_clearance feature and constraint (builtin_geometry.cpp)
void register_energy_features(Registry& r);  // force_energy, skin_accel_energy (builtin_energy_features.cpp)
void register_grasp_features(Registry& r);  // grasp_position, grasp_load (builtin_grasp_features.cpp)
void register_contact_constraints(Registry& r);  // workspace, friction_cone, contact_normal_force (builtin_contact_constraints.cpp)

// Read `key` as a finger name of the hand; an error lists the hand's fingers. -1 on error.
int read_finger(YamlReader& r, const std::string& key, const HandModel& hand);
// Read `key` as a moving joint name of the hand; returns its q index, -1 on error.
int read_dof(YamlReader& r, const std::string& key, const HandModel& hand);

}  // namespace dexphase::control::builtin
