# dexphase::control: the paper's framework and what a task is made of, in folders by
# concern (docs/architecture.md):
#   core/     phases, chains, exits, events, c.d.f.s, constraints, data manager, recorder,
#             task, executive, the hand backend seam, the plugin interfaces and registry
#   model/    the hand model (URDF), kinematics, geometry (FCL), grasp, obstacle motion
#   spec/     diagnostics, YAML reading, task and scene specs, loading, checking, overrides
#   builtin/  dexphase's own plugin types: laws/ trajectories/ actions/ features/ constraints/
#   setup/    building an executive from a loaded scene (layout, gravity, geometry, period)
# Depends on std, Eigen, yaml-cpp, urdfdom (and FCL for geometric constraints, assimp and
# qhull for collision meshes) only:
# never on a simulator or a middleware (tests/layering_test.py checks the includes).
file(GLOB_RECURSE DEXPHASE_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# FCL 0.7 for link/obstacle distances (geometry.cpp); a consumer's dexphaseConfig finds it too
find_package(fcl 0.7 REQUIRED)
dexphase_config_dependency("find_dependency(fcl 0.7)")

# collision meshes (model/mesh.cpp): assimp reads STL, OBJ and COLLADA (Debian's package
# installs assimpConfig.cmake: target assimp::assimp); qhull_r makes their convex hulls
# (QhullConfig.cmake: target Qhull::qhull_r). Private, but a static library's consumer
# links them too.
find_package(assimp 5 REQUIRED)
find_package(Qhull REQUIRED)
dexphase_config_dependency("find_dependency(assimp 5)")
dexphase_config_dependency("find_dependency(Qhull)")

add_library(dexphase_control ${DEXPHASE_CONTROL_SOURCES})
add_library(dexphase::control ALIAS dexphase_control)
set_target_properties(dexphase_control PROPERTIES EXPORT_NAME control OUTPUT_NAME dexphase_control)
target_include_directories(dexphase_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# the library's internal headers (builtin/builtins.hpp, model/penetration.hpp, ...)
target_include_directories(dexphase_control PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(dexphase_control
  PUBLIC Eigen3::Eigen yaml-cpp
  PRIVATE PkgConfig::URDFDOM fcl assimp::assimp Qhull::qhull_r)
target_compile_features(dexphase_control PUBLIC cxx_std_20)
dexphase_target_options(dexphase_control)

install(TARGETS dexphase_control EXPORT dexphaseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
