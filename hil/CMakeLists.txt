# dexphase::hil: the hardware-in-the-loop session, transport-agnostic (docs/hil.md):
# lifecycle and handshake, the real-time loop with absolute deadlines, per-cycle timing,
# watchdogs on both sides, the operator stop and the session log. Transports (bridge/dds,
# bridge/can) implement its link interfaces (link.hpp). Depends on dexphase::control only.
file(GLOB DEXPHASE_HIL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
find_package(Threads REQUIRED)

add_library(dexphase_hil ${DEXPHASE_HIL_SOURCES})
add_library(dexphase::hil ALIAS dexphase_hil)
set_target_properties(dexphase_hil PROPERTIES EXPORT_NAME hil OUTPUT_NAME dexphase_hil)
target_include_directories(dexphase_hil PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexphase_hil PUBLIC dexphase::control Threads::Threads)
target_compile_features(dexphase_hil PUBLIC cxx_std_20)
dexphase_target_options(dexphase_hil)

install(TARGETS dexphase_hil EXPORT dexphaseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
