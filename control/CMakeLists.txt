# dexphase::control: phases, chains, events, features, c.d.f.s, constraints, control
# laws, kinematics, trajectories, data manager, task loading.
# Depends on std, Eigen, yaml-cpp, urdfdom (and FCL for geometric constraints) only:
# never on a simulator or a middleware (tests/layering_test.py checks the includes).
file(GLOB DEXPHASE_CONTROL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# FCL 0.7 for link/obstacle distances (geometry.cpp); a consumer's dexphaseConfig finds it too
find_package(fcl 0.7 REQUIRED)
dexphase_config_dependency("find_dependency(fcl 0.7)")
# the signal log's writer thread (signal_log.cpp)
find_package(Threads REQUIRED)
dexphase_config_dependency("find_dependency(Threads)")

add_library(dexphase_control ${DEXPHASE_CONTROL_SOURCES})
add_library(dexphase::control ALIAS dexphase_control)
set_target_properties(dexphase_control PROPERTIES EXPORT_NAME control OUTPUT_NAME dexphase_control)
target_include_directories(dexphase_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexphase_control
  PUBLIC Eigen3::Eigen yaml-cpp
  PRIVATE PkgConfig::URDFDOM fcl $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> Threads::Threads)
target_compile_features(dexphase_control PUBLIC cxx_std_20)
dexphase_target_options(dexphase_control)

install(TARGETS dexphase_control EXPORT dexphaseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
