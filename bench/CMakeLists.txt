# Benchmarks (Google Benchmark). Built only when the package is found; not run by ctest.
add_executable(grainpile_bench grainpile_bench.cpp)
target_link_libraries(grainpile_bench PRIVATE grainpile benchmark::benchmark SUNDIALS::nvecserial)
# BM_LinearCombination times the project's N_Vector operations (src/integrate/vector_ops.hpp).
target_include_directories(grainpile_bench PRIVATE ${CMAKE_SOURCE_DIR}/src)
target_compile_definitions(grainpile_bench PRIVATE
  GRAINPILE_BENCH_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# Fixed work for profilers (callgrind, perf): see the comment at the top of the file.
add_executable(grainpile_profile profile_driver.cpp)
target_link_libraries(grainpile_profile PRIVATE grainpile)
target_compile_definitions(grainpile_profile PRIVATE
  GRAINPILE_BENCH_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}")

# The grainpile side of compare_lammps.sh.
add_executable(grainpile_lammps_compare lammps_compare.cpp)
target_link_libraries(grainpile_lammps_compare PRIVATE grainpile)
target_compile_definitions(grainpile_lammps_compare PRIVATE
  GRAINPILE_BENCH_CACHE_DIR="${CMAKE_CURRENT_BINARY_DIR}")
