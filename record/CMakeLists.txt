# dexphase::record: what a run leaves behind and how it is read back: the signal log
# (signals.csv, written by a thread off the tick path), the task's signals, the run
# folder's outputs (summary.json, events.jsonl, atomic writes), the run reader, the
# transition metrics of the paper's Figure 5 and the task graph (DOT). Built on
# dexphase::control; control/ never includes it (tests/layering_test.py).
file(GLOB DEXPHASE_RECORD_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM DEXPHASE_RECORD_SOURCES ${CMAKE_CURRENT_SOURCE_DIR}/src/signal_h5.cpp)

# the signal log's writer thread (signal_log.cpp)
find_package(Threads REQUIRED)
dexphase_config_dependency("find_dependency(Threads)")
# signals.h5 (signal_h5.cpp): the HDF5 C library (Debian's libhdf5-dev, serial), in a
# module of its own that the signal log loads (dlopen) when a run asks for HDF5: HDF5 and
# its 30 libraries (curl, krb5, ...) would otherwise add about 5 ms to every process start
find_package(HDF5 REQUIRED COMPONENTS C)

add_library(dexphase_record ${DEXPHASE_RECORD_SOURCES})
add_library(dexphase::record ALIAS dexphase_record)
set_target_properties(dexphase_record PROPERTIES EXPORT_NAME record OUTPUT_NAME dexphase_record)
target_include_directories(dexphase_record PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(dexphase_record
  PUBLIC dexphase::control
  PRIVATE $<BUILD_INTERFACE:nlohmann_json::nlohmann_json> Threads::Threads)
target_link_libraries(dexphase_record PRIVATE ${CMAKE_DL_LIBS})
# where signal_log.cpp looks for the module: beside the executable (../lib/dexphase, the
# build tree's and an installed tree's layout alike), then the installed library folder
target_compile_definitions(dexphase_record PRIVATE
  DEXPHASE_RECORD_H5_MODULE_INSTALLED="${CMAKE_INSTALL_FULL_LIBDIR}/dexphase/libdexphase_record_h5.so")

add_library(dexphase_record_h5 MODULE src/signal_h5.cpp)
set_target_properties(dexphase_record_h5 PROPERTIES
  OUTPUT_NAME dexphase_record_h5
  LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/lib/dexphase
  CXX_VISIBILITY_PRESET hidden)
target_include_directories(dexphase_record_h5 SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(dexphase_record_h5 PRIVATE ${HDF5_C_LIBRARIES})
target_compile_features(dexphase_record_h5 PRIVATE cxx_std_20)
dexphase_target_options(dexphase_record_h5)
# every program that records (the command line, the tests) can write signals.h5
add_dependencies(dexphase_record dexphase_record_h5)
target_compile_features(dexphase_record PUBLIC cxx_std_20)
dexphase_target_options(dexphase_record)

install(TARGETS dexphase_record_h5 LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/dexphase)
install(TARGETS dexphase_record EXPORT dexphaseTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
        LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
