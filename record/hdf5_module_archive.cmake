# cmake -DOBJCOPY=... -DAR=... -DDIR=<HDF5's objects> -DOUT=<archive> -P hdf5_module_archive.cmake
# HDF5's objects with their references to libc's stderr and stdout renamed to
# dexphase_h5_stderr and dexphase_h5_stdout (defined in signal_h5.cpp), into one archive
# for libdexphase_record_h5.so (record/CMakeLists.txt says why).
file(GLOB objects ${DIR}/*.o)
if(NOT objects)
  message(FATAL_ERROR "no objects in ${DIR}")
endif()
foreach(o IN LISTS objects)
  execute_process(COMMAND ${OBJCOPY} --redefine-sym stderr=dexphase_h5_stderr --redefine-sym stdout=dexphase_h5_stdout ${o}
                  RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "objcopy failed on ${o}")
  endif()
endforeach()
file(REMOVE ${OUT})
execute_process(COMMAND ${AR} qcs ${OUT} ${objects} RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "ar failed for ${OUT}")
endif()
