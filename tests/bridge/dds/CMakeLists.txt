# The DDS bridge and the HIL sessions over it, between real processes (docs/hil.md).
# Real Cyclone DDS on loopback (the shipped configuration); every test its own domain id,
# as ctest runs them in parallel and a test counts what arrives on its topics:
#   57-59 hil_command_attack_test      60-69 hil_dds_test cases       70-74 security
#   75 dds_codec_test (StreamWire)     76 hil_dds_alloc_test          80-82 one owner
#   90-96 Fast DDS interop   120-133 lockstep   144 phase_relative   170-173 ROS 2 naming
#   140-143 tests/apps/suite_backend_test
# Labels: bridge (the codecs and the wire), hil (sessions); the tsan test preset runs both.
dexphase_add_test(dds_codec_test SOURCES dds_codec_test.cpp LIBS dexphase::bridge_dds LABEL bridge)
dexphase_add_test(hil_dds_alloc_test SOURCES hil_dds_alloc_test.cpp LIBS dexphase::bridge_dds dexphase::sim TIMEOUT 120
                  LABEL hil)

# `dexphase plant` and `dexphase run --backend dds` as separate processes: one ctest test
# per case of hil_dds_test.py, each on its own DDS domain (60-69). A case on a public hand
# model reads it from DEXPHASE_SHARED_DIR/hands and skips (exit 77, the reason printed)
# without it.
set(DEXPHASE_HIL_CASES identical_chains.grasp_cube identical_chains.acquire_lift_replace
                       identical_chains.allegro_acquire_lift_replace handshake_mismatch
                       plant_killed controller_killed sigint monitor plant_restarts_world plant_can_no_interface)
set(_domain 60)
foreach(case IN LISTS DEXPHASE_HIL_CASES)
  add_test(NAME hil_dds_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/hil_dds_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil_dds_test ${case} ${_domain})
  set_tests_properties(hil_dds_test.${case} PROPERTIES TIMEOUT 180 LABELS hil SKIP_RETURN_CODE 77
                       ENVIRONMENT "DEXPHASE_SHARED_DIR=${DEXPHASE_SHARED_DIR}")
  math(EXPR _domain "${_domain} + 1")
endforeach()
# lockstep (docs/hil.md, "Lockstep"): every shipped scene a DDS plant serves gives the
# simulation's signals.csv and events.jsonl byte for byte (the masked columns aside); the
# real_hands scenes skip without DEXPHASE_SHARED_DIR/hands. Domains from 120.
set(_domain 120)
foreach(case IN ITEMS lockstep.grasp_cube lockstep.acquire_lift_replace lockstep.acquire_lift_replace_command_delay
                      lockstep.obstacles
                      lockstep.event_detection_carry lockstep.examples_full_scene lockstep.examples_two_finger_grasp
                      lockstep.allegro_acquire_lift_replace lockstep.franka_grasp_hold_release lockstep.leap_grasp
                      lockstep.robotiq_2f85_grasp_hold_release lockstep_lost_answer
                      lockstep.regrasp_three_hold_one_regrasps lockstep.allegro_three_hold_one_regrasps)
  add_test(NAME hil_dds_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/hil_dds_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil_dds_test ${case} ${_domain})
  set_tests_properties(hil_dds_test.${case} PROPERTIES TIMEOUT 300 LABELS hil SKIP_RETURN_CODE 77
                       ENVIRONMENT "DEXPHASE_SHARED_DIR=${DEXPHASE_SHARED_DIR}")
  math(EXPR _domain "${_domain} + 1")
endforeach()
# lockstep with phase-relative disturbances and obstacle motion (docs/scene-format.md,
# "Phase-relative timing"): domain 144
add_test(NAME hil_dds_test.lockstep.phase_relative
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/hil_dds_test.py $<TARGET_FILE:dexphase>
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil_dds_test lockstep.phase_relative 144)
set_tests_properties(hil_dds_test.lockstep.phase_relative PROPERTIES TIMEOUT 300 LABELS hil)
# one owner per session (docs/hil.md, "Safety and security"), domains from 80
set(_domain 80)
foreach(case IN ITEMS second_controller two_plants late_plant)
  add_test(NAME hil_dds_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/hil_dds_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil_dds_test ${case} ${_domain})
  set_tests_properties(hil_dds_test.${case} PROPERTIES TIMEOUT 180 LABELS hil)
  math(EXPR _domain "${_domain} + 1")
endforeach()

# DDS Security between real processes (docs/hil.md, "Deployment with DDS Security"): the
# identities come from scripts/make-lab-identities.sh at run time; an intruder program of
# its own (plain Cyclone, not the bridge) writes the command topic with and without
# credentials. Domains 70-74.
add_executable(dds_attacker ${DEXPHASE_TESTS_DIR}/support/dds_attacker.cpp)
target_link_libraries(dds_attacker PRIVATE dexphase::bridge_dds)
dexphase_target_options(dds_attacker)
# the writing thread's allocations with security, against a hand side in another process
# (domain 74: the file-checking case below creates no DDS participant)
add_executable(dds_pong ${DEXPHASE_TESTS_DIR}/support/dds_pong.cpp)
target_link_libraries(dds_pong PRIVATE dexphase::bridge_dds)
dexphase_target_options(dds_pong)
dexphase_add_test(hil_dds_security_alloc_test SOURCES hil_dds_security_alloc_test.cpp LIBS dexphase::bridge_dds
                  TIMEOUT 180 LABEL hil)
target_compile_definitions(hil_dds_security_alloc_test PRIVATE DEXPHASE_DDS_PONG="$<TARGET_FILE:dds_pong>")
add_dependencies(hil_dds_security_alloc_test dds_pong)
set(DEXPHASE_HIL_SECURITY_CASES identical_chains attack_unauthenticated attack_unpermitted attack_without_security
                                bad_security_files)
set(_domain 70)
foreach(case IN LISTS DEXPHASE_HIL_SECURITY_CASES)
  add_test(NAME hil_dds_security_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/hil_dds_security_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil_dds_security_test ${case} ${_domain}
                   $<TARGET_FILE:dds_attacker>)
  set_tests_properties(hil_dds_security_test.${case} PROPERTIES TIMEOUT 240 LABELS hil)
  math(EXPR _domain "${_domain} + 1")
endforeach()
# a rogue writer on the command topic: nothing it sends is applied (domains 57, 58, 59: one per
# test, as ctest runs them in parallel)
dexphase_add_test(hil_command_attack_test SOURCES hil_command_attack_test.cpp
                  LIBS dexphase::bridge_dds dexphase::sim TIMEOUT 180 LABEL bridge)

# ROS 2 naming (docs/hil.md, "ROS 2"). ros2_msgs_test: the shipped .msg files, the ROS 2
# IDL and the bridge's own IDL have the same fields. ros2_listener: a reader built only from
# ROS 2's names, its types from the .msg files through ROS 2's mapping (ros2_idl.py), in a
# process of its own. Late joiners and `monitor --once` (docs/hil.md, "Watching a
# session"). Domains 170-179.
add_test(NAME ros2_msgs_test
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/ros2_msgs_test.py ${PROJECT_SOURCE_DIR})
set_tests_properties(ros2_msgs_test PROPERTIES LABELS bridge)
find_package(CycloneDDS REQUIRED)  # idlc_generate and CycloneDDS::ddsc in this directory
file(GLOB DEXPHASE_ROS2_MSGS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/ros2/dexphase_msgs/msg/*.msg)
set(_ros2_idl ${CMAKE_CURRENT_BINARY_DIR}/ros2_msgs/ros2_msgs.idl)
add_custom_command(OUTPUT ${_ros2_idl}
                   COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_BINARY_DIR}/ros2_msgs
                   COMMAND Python3::Interpreter ${DEXPHASE_TESTS_DIR}/support/ros2_idl.py dexphase_msgs ${_ros2_idl}
                           ${DEXPHASE_ROS2_MSGS}
                   DEPENDS ${DEXPHASE_ROS2_MSGS} ${DEXPHASE_TESTS_DIR}/support/ros2_idl.py
                   COMMENT "ROS 2's DDS types of ros2/dexphase_msgs/msg")
idlc_generate(TARGET ros2_listener_idl FILES ${_ros2_idl})
# idlc's generated C, not held to the project's warning flags
add_library(ros2_listener_types STATIC ${CMAKE_CURRENT_BINARY_DIR}/ros2_msgs.c)
target_include_directories(ros2_listener_types PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(ros2_listener_types PUBLIC CycloneDDS::ddsc)
add_dependencies(ros2_listener_types ros2_listener_idl_generate)
add_executable(ros2_listener ${DEXPHASE_TESTS_DIR}/support/ros2_listener.cpp)
target_link_libraries(ros2_listener PRIVATE ros2_listener_types)
dexphase_target_options(ros2_listener)
set(_domain 170)
foreach(case IN ITEMS late_monitor monitor_once_sessions ros2_naming naming_errors)
  add_test(NAME hil_dds_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/hil_dds_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil_dds_test ${case} ${_domain})
  set_tests_properties(hil_dds_test.${case} PROPERTIES TIMEOUT 400 LABELS hil
                       ENVIRONMENT "DEXPHASE_ROS2_LISTENER=$<TARGET_FILE:ros2_listener>")
  math(EXPR _domain "${_domain} + 1")
endforeach()

# A second DDS implementation (docs/hil.md, "Fast DDS and other implementations"): eProsima
# Fast DDS 2.9 (libfastrtps-dev) and its generator fastddsgen, from the same IDL files
# (through bridge/dds/idl/fastdds_idl.py: fastddsgen 2.3 drops arrays of bounded strings
# when reading). fastdds_listener subscribes to a session, fastdds_plant serves the scene's
# Bullet world as the hand side; neither links the bridge (Cyclone). Domains 90-99.
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(DEXPHASE_FASTDDSGEN fastddsgen REQUIRED)
set(_fastdds_dir ${CMAKE_CURRENT_BINARY_DIR}/fastdds)
set(_fastdds_sources)
foreach(idl IN ITEMS dexphase_hand dexphase_msgs)
  set(_out ${_fastdds_dir}/${idl}.cxx ${_fastdds_dir}/${idl}PubSubTypes.cxx ${_fastdds_dir}/${idl}.h
           ${_fastdds_dir}/${idl}PubSubTypes.h)
  add_custom_command(OUTPUT ${_out}
                     COMMAND ${CMAKE_COMMAND} -E make_directory ${_fastdds_dir}/idl
                     COMMAND Python3::Interpreter ${PROJECT_SOURCE_DIR}/bridge/dds/idl/fastdds_idl.py
                             ${PROJECT_SOURCE_DIR}/bridge/dds/idl/${idl}.idl ${_fastdds_dir}/idl/${idl}.idl
                     COMMAND ${DEXPHASE_FASTDDSGEN} -d ${_fastdds_dir} -replace ${_fastdds_dir}/idl/${idl}.idl
                             > ${_fastdds_dir}/${idl}.log
                     DEPENDS ${PROJECT_SOURCE_DIR}/bridge/dds/idl/${idl}.idl
                             ${PROJECT_SOURCE_DIR}/bridge/dds/idl/fastdds_idl.py
                     COMMENT "Fast DDS types of ${idl}.idl (fastddsgen)")
  list(APPEND _fastdds_sources ${_fastdds_dir}/${idl}.cxx ${_fastdds_dir}/${idl}PubSubTypes.cxx)
endforeach()
# fastddsgen's generated C++, not held to the project's warning flags
add_library(fastdds_types STATIC ${_fastdds_sources})
target_include_directories(fastdds_types PUBLIC ${_fastdds_dir})
target_link_libraries(fastdds_types PUBLIC fastrtps fastcdr)
add_executable(fastdds_listener ${DEXPHASE_TESTS_DIR}/support/fastdds_listener.cpp)
target_link_libraries(fastdds_listener PRIVATE fastdds_types)
dexphase_target_options(fastdds_listener)
add_executable(fastdds_plant ${DEXPHASE_TESTS_DIR}/support/fastdds_plant.cpp)
target_link_libraries(fastdds_plant PRIVATE fastdds_types dexphase::hil dexphase::sim dexphase::control)
dexphase_target_options(fastdds_plant)
set(_domain 90)
foreach(case IN ITEMS fastdds.subscriber fastdds.subscriber_late fastdds.subscriber_ros2 fastdds.subscriber_ros2_late
                      fastdds.plant_lockstep fastdds.plant_lockstep_ros2 fastdds.plant_realtime)
  add_test(NAME hil_dds_test.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/hil_dds_test.py $<TARGET_FILE:dexphase>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/hil_dds_test ${case} ${_domain})
  set_tests_properties(hil_dds_test.${case} PROPERTIES TIMEOUT 300 LABELS hil
                       ENVIRONMENT "DEXPHASE_FASTDDS_LISTENER=$<TARGET_FILE:fastdds_listener>;DEXPHASE_FASTDDS_PLANT=$<TARGET_FILE:fastdds_plant>")
  math(EXPR _domain "${_domain} + 1")
endforeach()
