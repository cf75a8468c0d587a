// Internal: registration of dexphase's own plugin types, and helpers their factories share.
#pragma once

#include <string>

#include "dexphase/control/core/registry.hpp"

namespace dexphase::control::builtin {

// Every built-in type, from the one list (register.cpp). A file of plugin types has one
// registration function, declared here and called from that list.
void register_all(Registry& r);

void register_features(Registry& r);              // features/features.cpp
void register_contact_features(Registry& r);      // features/contact_features.cpp
void register_energy_features(Registry& r);       // features/energy_features.cpp: force_energy, skin_accel_energy
void register_grasp_features(Registry& r);        // features/grasp_features.cpp: grasp_position, grasp_load
void register_laws(Registry& r);                  // laws/joint_laws.cpp
void register_cartesian_laws(Registry& r);        // laws/cartesian_impedance.cpp
void register_force_laws(Registry& r);            // laws/force.cpp
void register_object_laws(Registry& r);           // laws/object_impedance.cpp
void register_trajectories(Registry& r);          // trajectories/joint_trajectories.cpp
void register_cartesian_trajectories(Registry& r);  // trajectories/cartesian_trajectories.cpp
void register_actions(Registry& r);               // actions/joint_actions.cpp: alert and startup actions
void register_cartesian_actions(Registry& r);     // actions/cartesian_actions.cpp
void register_constraints(Registry& r);           // constraints/constraints.cpp
void register_contact_constraints(Registry& r);   // constraints/contact_constraints.cpp: workspace, friction_cone, contact_normal_force
void register_geometry(Registry& r);              // constraints/clearance.cpp: link_clearance feature and constraint

// Read `key` as a finger name of the hand; an error lists the hand's fingers. -1 on error.
int read_finger(YamlReader& r, const std::string& key, const HandModel& hand);
// Read `key` as a moving joint name of the hand; returns its q index, -1 on error.
int read_dof(YamlReader& r, const std::string& key, const HandModel& hand);

}  // namespace dexphase::control::builtin
