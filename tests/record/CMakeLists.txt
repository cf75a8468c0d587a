# record/: the run-output library
dexphase_add_test(task_graph_test SOURCES task_graph_test.cpp LIBS dexphase::record)
dexphase_add_test(run_outputs_test SOURCES run_outputs_test.cpp LIBS dexphase::record)
dexphase_add_test(transition_metrics_test SOURCES transition_metrics_test.cpp LIBS dexphase::record)
# the run-folder reader behind `dexphase plot`
dexphase_add_test(run_reader_test SOURCES run_reader_test.cpp LIBS dexphase::record)
# the signal log in HDF5, read back with the HDF5 C library, and its ring options
find_package(HDF5 REQUIRED COMPONENTS C)
dexphase_add_test(signal_log_h5_test SOURCES signal_log_h5_test.cpp LIBS dexphase::record ${HDF5_C_LIBRARIES})
target_include_directories(signal_log_h5_test SYSTEM PRIVATE ${HDF5_C_INCLUDE_DIRS})
# signals.csv's numbers: the private formatter against std::to_chars
dexphase_add_test(csv_number_test SOURCES csv_number_test.cpp LIBS dexphase::record)
target_include_directories(csv_number_test PRIVATE ${PROJECT_SOURCE_DIR}/record/src)
