# dexphase::record: what a run leaves behind and how it is read back: the signal log
# (signals.csv, written by a thread off the tick path), the task's signals, the run
# folder's outputs (summary.json, events.jsonl, atomic writes), the run reader, the
# transition metrics of the paper's Figure 5 and the task graph (DOT). Built on
# dexphase::control; control/ never includes it (tests/layering_test.py).
file(GLOB DEXPHASE_RECORD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)

# the signal log's writer thread (signal_log.cpp)
find_package(Threads REQUIRED)
dexphase_config_dependency("find_dependency(Threads)")

add_library(dexphase_record ${DEXPHASE_RECORD_SOURCES})
add_library(dexphase::record ALIAS dexphase_record)
set_target_properties(dexphase_record PROPERTIES EXPORT_NAME record OUTPUT_NAME dexphase_record)
target_include_directories(dexphase_record PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexphase_record
  PUBLIC dexphase::control
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> Threads::Threads)
target_compile_features(dexphase_record PUBLIC cxx_std_20)
dexphase_target_options(dexphase_record)

install(TARGETS dexphase_record EXPORT dexphaseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
