# Helpers that put the project's own build settings on its own targets only.

if(DEXPHASE_SANITIZE AND DEXPHASE_TSAN)
  message(FATAL_ERROR "DEXPHASE_SANITIZE (AddressSanitizer) and DEXPHASE_TSAN (ThreadSanitizer) cannot be combined: "
                      "configure one build directory for each (presets sanitize and tsan)")
endif()

# dexphase_target_options(<target>): warnings (as errors when DEXPHASE_WERROR) and
# sanitizers for a target of this project. Third-party code never sees these flags.
function(dexphase_target_options target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wshadow
                         -Wnon-virtual-dtor -Wold-style-cast -Wcast-align
                         -Woverloaded-virtual -Wnull-dereference)
  if(DEXPHASE_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
  if(DEXPHASE_SANITIZE)
    target_compile_options(${target} PRIVATE -fsanitize=address,undefined
                           -fno-omit-frame-pointer -fno-sanitize-recover=all)
    target_link_options(${target} PRIVATE -fsanitize=address,undefined)
  endif()
  if(DEXPHASE_TSAN)
    target_compile_options(${target} PRIVATE -fsanitize=thread -fno-omit-frame-pointer)
    target_link_options(${target} PRIVATE -fsanitize=thread)
  endif()
endfunction()
