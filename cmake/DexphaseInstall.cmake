# Installing dexphase as a CMake package: `find_package(dexphase)` then link
# dexphase::control (and, as they come, dexphase::sim, dexphase::bridge, dexphase::hil).
#
# Each layer installs its library into the one export set `dexphaseTargets`:
#   install(TARGETS dexphase_<layer> EXPORT dexphaseTargets ...)
# and names what its exported target needs from the system, so that dexphaseConfig.cmake
# finds it for a consumer before the targets are imported:
#   dexphase_config_dependency("find_dependency(Bullet)")
# (a line of CMake, run in the consumer's dexphaseConfig.cmake). The top-level
# CMakeLists.txt includes this file before the layers and calls dexphase_install_package()
# after them.

include(CMakePackageConfigHelpers)

set(DEXPHASE_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/dexphase
    CACHE STRING "Where dexphaseConfig.cmake is installed, relative to the prefix")

# dexphase_config_dependency(<cmake line>): run <cmake line> in dexphaseConfig.cmake
# before the exported targets are imported.
function(dexphase_config_dependency line)
  set_property(GLOBAL APPEND PROPERTY DEXPHASE_CONFIG_DEPENDENCIES "${line}")
endfunction()

# dexphase_install_package(): the export set, dexphaseConfig.cmake and its version file.
function(dexphase_install_package)
  # the dependencies of the layers beyond control/ (control's are in dexphaseConfig.cmake.in)
  get_property(_dexphase_deps GLOBAL PROPERTY DEXPHASE_CONFIG_DEPENDENCIES)
  set(DEXPHASE_LAYER_DEPENDENCIES "")
  foreach(_line IN LISTS _dexphase_deps)
    string(APPEND DEXPHASE_LAYER_DEPENDENCIES "${_line}\n")
  endforeach()

  install(EXPORT dexphaseTargets
          NAMESPACE dexphase::
          FILE dexphaseTargets.cmake
          DESTINATION ${DEXPHASE_INSTALL_CMAKEDIR})

  configure_package_config_file(
    ${PROJECT_SOURCE_DIR}/cmake/dexphaseConfig.cmake.in
    ${PROJECT_BINARY_DIR}/cmake/dexphaseConfig.cmake
    INSTALL_DESTINATION ${DEXPHASE_INSTALL_CMAKEDIR})
  # 0.x: minor versions may break the API
  write_basic_package_version_file(
    ${PROJECT_BINARY_DIR}/cmake/dexphaseConfigVersion.cmake
    VERSION ${PROJECT_VERSION}
    COMPATIBILITY SameMinorVersion)

  install(FILES ${PROJECT_BINARY_DIR}/cmake/dexphaseConfig.cmake
                ${PROJECT_BINARY_DIR}/cmake/dexphaseConfigVersion.cmake
          DESTINATION ${DEXPHASE_INSTALL_CMAKEDIR})
endfunction()
