# record/: the run-output library
dexphase_add_test(task_graph_test SOURCES task_graph_test.cpp LIBS dexphase::record)
dexphase_add_test(run_outputs_test SOURCES run_outputs_test.cpp LIBS dexphase::record)
dexphase_add_test(transition_metrics_test SOURCES transition_metrics_test.cpp LIBS dexphase::record)
# the run-folder reader behind `dexphase plot`
dexphase_add_test(run_reader_test SOURCES run_reader_test.cpp LIBS dexphase::record)
