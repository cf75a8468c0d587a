# dexphase::bridge_can: the CAN transport (docs/can-protocol.md). Protocol and codecs
# (pure functions on can_frame / canfd_frame), the bus-load budget, the DBC file of the
# layout, SocketCAN raw sockets, and the CAN links of a HIL session (hil/link.hpp):
# CanHand on the controller side, CanPlantLink on the hand side.
file(GLOB DEXPHASE_BRIDGE_CAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

add_library(dexphase_bridge_can ${DEXPHASE_BRIDGE_CAN_SOURCES})
add_library(dexphase::bridge_can ALIAS dexphase_bridge_can)
set_target_properties(dexphase_bridge_can PROPERTIES EXPORT_NAME bridge_can OUTPUT_NAME dexphase_bridge_can)
target_include_directories(dexphase_bridge_can PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexphase_bridge_can PUBLIC dexphase::control dexphase::hil)
# frame authentication (CMAC-AES through EVP_MAC, docs/can-protocol.md): OpenSSL 3 libcrypto
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
target_link_libraries(dexphase_bridge_can PRIVATE OpenSSL::Crypto)
dexphase_config_dependency("find_dependency(OpenSSL 3 COMPONENTS Crypto)")
target_compile_features(dexphase_bridge_can PUBLIC cxx_std_20)
dexphase_target_options(dexphase_bridge_can)

install(TARGETS dexphase_bridge_can EXPORT dexphaseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
