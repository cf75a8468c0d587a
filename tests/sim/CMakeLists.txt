# sim/: the Bullet world, the simulated hand, its sensors
dexphase_add_test(sim_kinematics_test SOURCES sim_kinematics_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_world_test SOURCES sim_world_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_simulation_test SOURCES sim_simulation_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_sensors_test SOURCES sim_sensors_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_declared_fingers_test SOURCES sim_declared_fingers_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_hand_test SOURCES sim_hand_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_determinism_test SOURCES sim_determinism_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_alloc_test SOURCES sim_alloc_test.cpp LIBS dexphase::sim)
dexphase_add_test(sim_non_finite_test SOURCES sim_non_finite_test.cpp LIBS dexphase::sim)
dexphase_add_test(geometry_bullet_test SOURCES geometry_bullet_test.cpp LIBS dexphase::sim)
# collision meshes: Bullet's hull against FCL's Convex (sim/src/bullet_convert.hpp), a ball on a hull
dexphase_add_test(mesh_bullet_test SOURCES mesh_bullet_test.cpp LIBS dexphase::sim fcl)
target_include_directories(mesh_bullet_test PRIVATE ${PROJECT_SOURCE_DIR}/sim/src)
dexphase_add_test(acquire_lift_replace_test SOURCES acquire_lift_replace_test.cpp LIBS dexphase::sim dexphase::record TIMEOUT 900)
# a soft limit on Place's impedance force, acting while its startup ramps the force
dexphase_add_test(soft_reaction_place_test SOURCES soft_reaction_place_test.cpp LIBS dexphase::sim TIMEOUT 300)
dexphase_add_test(sim_mimic_test SOURCES sim_mimic_test.cpp LIBS dexphase::sim)
dexphase_add_test(real_hands_test SOURCES real_hands_test.cpp LIBS dexphase::sim TIMEOUT 600)
# three fingers hold while a fourth regrasps (scenes/regrasp/), over seeded variants
dexphase_add_test(regrasp_test SOURCES regrasp_test.cpp LIBS dexphase::sim TIMEOUT 600)
# HandModel::mass_matrix against Bullet's articulated-body accelerations
dexphase_add_test(sim_mass_matrix_test SOURCES sim_mass_matrix_test.cpp LIBS dexphase::sim)
dexphase_add_test(world_triggers_test SOURCES world_triggers_test.cpp LIBS dexphase::sim)
