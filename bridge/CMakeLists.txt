# bridge/: transports between the controller and a hand (or a plant standing in for one).
# One library target per transport, each in its own folder:
#   dds/  dexphase::bridge_dds  (Cyclone DDS C API, types from IDL through idlc)
#   can/  dexphase::bridge_can  (SocketCAN raw sockets, classic CAN and CAN FD)
foreach(transport dds can)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${transport}/CMakeLists.txt)
    add_subdirectory(${transport})
  endif()
endforeach()
