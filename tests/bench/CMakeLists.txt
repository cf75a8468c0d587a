# bench/: the helpers the benchmarks share (the benchmarks themselves are not tests)
dexphase_add_test(hull_primitives_test SOURCES hull_primitives_test.cpp LIBS dexphase::control)
target_include_directories(hull_primitives_test PRIVATE ${PROJECT_SOURCE_DIR}/bench)
