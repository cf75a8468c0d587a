# dexphase::bridge_dds: the hand's protocol over Cyclone DDS (C API). The types come from
# idl/dexphase_hand.idl through idlc in the build; codecs between them and the control
# structs are pure functions (codec.hpp). DdsHand is the controller-side HandBackend
# (hil::ControllerLink), DdsPlantLink / DdsPlantServer serve any HandBackend on the hand
# side (hil::PlantLink). docs/hil.md describes topics, types and QoS.
find_package(CycloneDDS REQUIRED)

idlc_generate(TARGET dexphase_dds_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/dexphase_hand.idl)
# the same types under ROS 2's names (DdsOptions::naming kRos2, docs/hil.md "ROS 2")
idlc_generate(TARGET dexphase_dds_ros2_idl FILES ${CMAKE_CURRENT_SOURCE_DIR}/idl/dexphase_msgs.idl)
# the generated C types in a library of their own: Cyclone's generated code, not held to
# the project's C++ warning flags
add_library(dexphase_dds_types STATIC ${CMAKE_CURRENT_BINARY_DIR}/dexphase_hand.c
                                      ${CMAKE_CURRENT_BINARY_DIR}/dexphase_msgs.c)
target_include_directories(dexphase_dds_types PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_BINARY_DIR}>)
target_link_libraries(dexphase_dds_types PUBLIC CycloneDDS::ddsc)
add_dependencies(dexphase_dds_types dexphase_dds_idl_generate dexphase_dds_ros2_idl_generate)

# the shipped loopback configuration, compiled in as the default
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds-loopback.xml DEXPHASE_DDS_LOOPBACK_XML)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/loopback_config.cpp.in
               ${CMAKE_CURRENT_BINARY_DIR}/loopback_config.cpp @ONLY)

file(GLOB DEXPHASE_BRIDGE_DDS_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(dexphase_bridge_dds ${DEXPHASE_BRIDGE_DDS_SOURCES} ${CMAKE_CURRENT_BINARY_DIR}/loopback_config.cpp)
add_library(dexphase::bridge_dds ALIAS dexphase_bridge_dds)
set_target_properties(dexphase_bridge_dds PROPERTIES EXPORT_NAME bridge_dds OUTPUT_NAME dexphase_bridge_dds)
target_include_directories(dexphase_bridge_dds PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexphase_bridge_dds PUBLIC dexphase::control dexphase::hil dexphase_dds_types CycloneDDS::ddsc)
target_compile_definitions(dexphase_bridge_dds PUBLIC
  DEXPHASE_DDS_LOOPBACK_CONFIG_FILE="${CMAKE_CURRENT_SOURCE_DIR}/cyclonedds-loopback.xml")
target_compile_features(dexphase_bridge_dds PUBLIC cxx_std_20)
dexphase_target_options(dexphase_bridge_dds)
