# dexphase::sim: the Bullet world that simulates a hand, its objects and its workspace,
# the sensor models, and `SimHand`, the simulated HandBackend (docs/simulation.md).
# Depends on dexphase::control and Bullet in double precision only; never on DDS or CAN
# (tests/layering_test.py checks the includes).
#
# Bullet comes through pkg-config `bullet-float64`: it carries -DBT_USE_DOUBLE_PRECISION,
# which must reach every translation unit that includes a Bullet header (float headers
# against float64 libraries corrupt the heap), so the target links it PUBLIC-ly.
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet-float64)

file(GLOB DEXPHASE_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

add_library(dexphase_sim ${DEXPHASE_SIM_SOURCES})
add_library(dexphase::sim ALIAS dexphase_sim)
set_target_properties(dexphase_sim PROPERTIES EXPORT_NAME sim OUTPUT_NAME dexphase_sim)
target_include_directories(dexphase_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexphase_sim PUBLIC dexphase::control PkgConfig::BULLET)
target_compile_features(dexphase_sim PUBLIC cxx_std_20)
dexphase_target_options(dexphase_sim)

install(TARGETS dexphase_sim EXPORT dexphaseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})

# a consumer's dexphaseConfig.cmake finds Bullet (double) before importing dexphase::sim
dexphase_config_dependency("if(NOT TARGET PkgConfig::BULLET)
  pkg_check_modules(BULLET QUIET IMPORTED_TARGET bullet-float64)
  if(NOT BULLET_FOUND)
    set(dexphase_FOUND FALSE)
    set(dexphase_NOT_FOUND_MESSAGE \"dexphase::sim needs Bullet in double precision (pkg-config bullet-float64, Debian: libbullet-dev)\")
    return()
  endif()
endif()")
