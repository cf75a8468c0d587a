# control/: one folder per concern, as control/src/ (docs/architecture.md)
# core/
dexphase_add_test(cdf_test SOURCES core/cdf_test.cpp LIBS dexphase::control)
dexphase_add_test(executive_test SOURCES core/executive_test.cpp LIBS dexphase::control)
# an event's persistence before it commits; alerts cancelled when the confidence falls back
dexphase_add_test(event_persistence_test SOURCES core/event_persistence_test.cpp LIBS dexphase::control)
# soft-constraint reactions in the trajectory, an alert and the startup; back-off rates
dexphase_add_test(soft_reaction_test SOURCES core/soft_reaction_test.cpp LIBS dexphase::control)
dexphase_add_test(index_test SOURCES core/index_test.cpp LIBS dexphase::control)
dexphase_add_test(hand_backend_test SOURCES core/hand_backend_test.cpp LIBS dexphase::control)
dexphase_add_test(tick_alloc_test SOURCES core/tick_alloc_test.cpp LIBS dexphase::control)
dexphase_add_test(manifest_test SOURCES core/manifest_test.cpp LIBS dexphase::control)
# the plant's command check, the simulated hand's and the plant session's refusals, the
# controller's fault on a non-finite frame
dexphase_add_test(command_guard_test SOURCES core/command_guard_test.cpp LIBS dexphase::sim dexphase::hil LABEL hil)
# model/
dexphase_add_test(hand_model_test SOURCES model/hand_model_test.cpp LIBS dexphase::control)
dexphase_add_test(hand_model_mimic_test SOURCES model/hand_model_mimic_test.cpp LIBS dexphase::control)
dexphase_add_test(hand_defaults_test SOURCES model/hand_defaults_test.cpp LIBS dexphase::control)
dexphase_add_test(geometry_test SOURCES model/geometry_test.cpp LIBS dexphase::control)
dexphase_add_test(grasp_test SOURCES model/grasp_test.cpp LIBS dexphase::control)
# collision meshes: formats, finding files, hulls and their cap, mass properties (the
# library's internal model/mesh.hpp)
dexphase_add_test(mesh_test SOURCES model/mesh_test.cpp LIBS dexphase::control)
target_include_directories(mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/control/src)
# spec/
dexphase_add_test(scene_loader_test SOURCES spec/scene_loader_test.cpp LIBS dexphase::control)
dexphase_add_test(own_hand_doc_test SOURCES spec/own_hand_doc_test.cpp LIBS dexphase::control)
# hand.package_path, hand.collision and hand.mesh: reading, --set, errors
dexphase_add_test(scene_mesh_test SOURCES spec/scene_mesh_test.cpp LIBS dexphase::control)
# the scene format's keys declared once (spec/fields.hpp): reading, --set paths, round trips
dexphase_add_test(spec_fields_test SOURCES spec/spec_fields_test.cpp LIBS dexphase::control)
dexphase_add_test(task_check_test SOURCES spec/task_check_test.cpp LIBS dexphase::control)
# the controller's world model (obstacle and table `model:`) and the roles of features in events
dexphase_add_test(world_model_test SOURCES spec/world_model_test.cpp LIBS dexphase::control)
dexphase_add_test(loader_fuzz_test SOURCES spec/loader_fuzz_test.cpp LIBS dexphase::control TIMEOUT 600)
# every scene number finite and in range; `check` accepts exactly what `run` builds
dexphase_add_test(scene_values_test SOURCES spec/scene_values_test.cpp LIBS dexphase::control)
dexphase_add_test(check_run_agree_test SOURCES spec/check_run_agree_test.cpp LIBS dexphase::sim TIMEOUT 600)
# builtin/
dexphase_add_test(control_laws_test
  SOURCES builtin/control_laws_test.cpp builtin/control_motion_test.cpp builtin/control_params_test.cpp
          builtin/control_alloc_test.cpp
  LIBS dexphase::control)
# the short-time energy features on synthetic signals
dexphase_add_test(energy_features_test SOURCES builtin/energy_features_test.cpp LIBS dexphase::control)
# torque_residual (the momentum observer), stress_rate_energy, HandModel::mass_matrix
dexphase_add_test(observer_features_test SOURCES builtin/observer_features_test.cpp LIBS dexphase::control)
# grasp_load's default direction
dexphase_add_test(grasp_features_test SOURCES builtin/grasp_features_test.cpp LIBS dexphase::control)
# the contact and workspace constraints
dexphase_add_test(contact_constraints_test SOURCES builtin/contact_constraints_test.cpp LIBS dexphase::control)
# setup/
# control::make_executive: period, gravity in B, layout and geometry as the scene says
dexphase_add_test(make_executive_test SOURCES setup/make_executive_test.cpp LIBS dexphase::control)
