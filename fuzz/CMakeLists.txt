# libFuzzer targets (GRAINPILE_FUZZ=ON, clang only); run them with fuzz/run_fuzz.sh.
# Not part of ctest: each run is open-ended and needs a sanitizer build.
add_executable(fuzz_config fuzz_config.cpp)
target_link_libraries(fuzz_config PRIVATE grainpile_cli)

add_executable(fuzz_state_csv fuzz_state_csv.cpp)
target_link_libraries(fuzz_state_csv PRIVATE grainpile_cli)

add_executable(fuzz_checkpoint fuzz_checkpoint.cpp)
target_link_libraries(fuzz_checkpoint PRIVATE grainpile)

foreach(target fuzz_config fuzz_state_csv fuzz_checkpoint)
  target_link_options(${target} PRIVATE -fsanitize=fuzzer)
endforeach()
