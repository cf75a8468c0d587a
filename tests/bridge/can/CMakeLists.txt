# CAN bridge tests (docs/can-protocol.md).
# On the host: the codecs, the bus-load budget, the DBC file and frame authentication, on bytes.
find_package(OpenSSL 3 REQUIRED COMPONENTS Crypto)
dexphase_add_test(can_codec_test SOURCES can_codec_test.cpp can_auth_test.cpp
                  LIBS dexphase::bridge_can OpenSSL::Crypto LABEL bridge)
target_include_directories(can_codec_test PRIVATE ${PROJECT_SOURCE_DIR}/bridge/can/src)  # link_common.hpp
# the classic skin channel on acquire_lift_replace's sensor frames (not labelled: no threads)
dexphase_add_test(can_skin_channel_test SOURCES can_skin_channel_test.cpp LIBS dexphase::bridge_can dexphase::sim)

# Inside user-mode Linux (tests/bridge/can/uml/): the can_uml_boot test boots ONE kernel, loads the
# CAN modules, creates vcan0 (CAN FD) and vcan1 (classic), runs the integration binaries
# and keeps their results; one ctest test per case reads its result (skipped, with the
# reason, when user-mode Linux cannot be used).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_executable(can_session_test can_session_test.cpp)
target_include_directories(can_session_test PRIVATE ${DEXPHASE_TESTS_DIR})
target_link_libraries(can_session_test PRIVATE dexphase::bridge_can dexphase::hil dexphase::sim nlohmann_json::nlohmann_json
                      GTest::gtest GTest::gtest_main)
# the CanCli cases run `dexphase plant` and `dexphase run` as processes
add_dependencies(can_session_test dexphase)
target_compile_definitions(can_session_test PRIVATE
  DEXPHASE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" DEXPHASE_SCENES_DIR="${PROJECT_SOURCE_DIR}/scenes"
  DEXPHASE_BIN="$<TARGET_FILE:dexphase>")
dexphase_target_options(can_session_test)
set(DEXPHASE_CAN_UML_DIR ${CMAKE_CURRENT_BINARY_DIR}/can_uml)
# The whole guest job takes about 700 s on a quiet machine (the two suites over CAN FD about
# 480 s of it), more on a loaded one (lockstep sessions run at the guest's pace): the timeout
# bounds a hung guest, not a slow one.
add_test(NAME can_uml_boot
         COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/uml/run_can_uml.py
                 --job-dir ${DEXPHASE_CAN_UML_DIR} --init ${CMAKE_CURRENT_SOURCE_DIR}/uml/can_uml_init.sh
                 --timeout 2400 $<TARGET_FILE:can_session_test>)
set_tests_properties(can_uml_boot PROPERTIES FIXTURES_SETUP can_uml TIMEOUT 2410 RUN_SERIAL TRUE)
foreach(case IN ITEMS IdenticalChainsOverCanFdAndCandumpDecodes ClassicAtTheBudgetRateCompletesTheTask
                      GripperFingersOnOneDofGiveIdenticalChains
                      SilentNodeTripsTheWatchdog InterfaceDownGoesToTheSafePhase
                      InjectedErrorFramesAreCountedAndBusOffIsAFault CanCli.IdenticalChainsThroughTheCommandLineOverCanFd
                      CanCli.InterfaceDownIsTheSafePhaseReason CanCli.BusOffIsTheSafePhaseReason
                      CanCli.EverySessionStartsFromTheInitialState CanAuthSession.ForgedStopChangesNothing
                      CanCli.LockstepAcquireLiftReplaceIsByteIdenticalOverCanFd CanCli.LockstepCarryIsByteIdenticalOverCanFd
                      CanCli.LockstepPhaseRelativePartsStartOnTheSimulationsTicksOverCanFd
                      CanCli.ObstacleSuiteGivesTheSimulationsVerdictsOverCanFd CanCli.ConstraintSuiteGivesTheSimulationsVerdictsOverCanFd
                      CanAuthSession.ReplayedCommandIsRefused CanAuthSession.RandomCommandFloodChangesNothing
                      WaitPeerHelloReturnsEachNewOfferOnce PollPeerHelloDeliversEachNewControllerHello
                      CanAuthSession.AuthenticatedLoopsAllocateNothing TwoHandSidesOnOneBusAreBothRefused)
  if(NOT case MATCHES "\\.")
    set(case CanSession.${case})
  endif()
  add_test(NAME can_uml.${case}
           COMMAND Python3::Interpreter ${CMAKE_CURRENT_SOURCE_DIR}/uml/can_uml_result.py
                   ${DEXPHASE_CAN_UML_DIR} can_session_test ${case})
  set_tests_properties(can_uml.${case} PROPERTIES FIXTURES_REQUIRED can_uml SKIP_RETURN_CODE 77 TIMEOUT 30)
endforeach()
