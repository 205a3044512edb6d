# Fuzzing: the readers of every file kind shimmy takes from outside (fuzz/harnesses.h).
# The harness library is built with the tests (their smoke run, tests/fuzz) and with
# SHIMMY_FUZZ (preset `fuzz`, clang), which adds one libFuzzer program per target.
add_library(shimmy_fuzz_harnesses harnesses.cpp)
target_link_libraries(shimmy_fuzz_harnesses PUBLIC shimmy::assemble shimmy::reduce shimmy::mesh PRIVATE shimmy::flags)

if(SHIMMY_FUZZ)
  foreach(target part_file model_file inp msh fe_h5 modes_h5 model_h5)
    add_executable(fuzz_${target} libfuzzer_target.cpp)
    target_compile_definitions(fuzz_${target} PRIVATE SHIMMY_FUZZ_TARGET=${target})
    target_link_libraries(fuzz_${target} PRIVATE shimmy_fuzz_harnesses shimmy::flags)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  endforeach()
endif()
