find_package(Catch2 2.13 REQUIRED)
include(Catch)

file(GLOB_RECURSE GRAINPILE_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(grainpile_tests ${GRAINPILE_TEST_SOURCES})
# unit/apps/ tests what the command decides (configuration, presets, run directories).
target_link_libraries(grainpile_tests PRIVATE grainpile grainpile_cli Catch2::Catch2WithMain
  SUNDIALS::nvecserial)
# The project's N_Vector operations (src/integrate/vector_ops.hpp) are tested directly.
target_include_directories(grainpile_tests PRIVATE ${CMAKE_SOURCE_DIR}/src)
# -w NoTests: a discovered name that matches no test case fails instead of passing empty.
catch_discover_tests(grainpile_tests EXTRA_ARGS -w NoTests)

# The fuzz targets' seeds and findings (fuzz/seeds/<target>/), replayed through the same
# entry points in this (non-sanitizer) build: each must end in a success or a clean error,
# without a crash or a hang (TIMEOUT). New findings of fuzz/run_fuzz.sh go into those folders.
foreach(target fuzz_config fuzz_state_csv fuzz_checkpoint)
  add_executable(replay_${target} ${CMAKE_SOURCE_DIR}/fuzz/${target}.cpp ${CMAKE_SOURCE_DIR}/fuzz/replay_main.cpp)
  target_link_libraries(replay_${target} PRIVATE grainpile_cli)
  add_test(NAME fuzz_seeds_${target} COMMAND replay_${target} ${CMAKE_SOURCE_DIR}/fuzz/seeds/${target})
  set_tests_properties(fuzz_seeds_${target} PROPERTIES TIMEOUT 120)
endforeach()

# End-to-end test of `grainpile fit` (needs bash and python3).
if(TARGET grainpile_app)
  add_test(NAME cli_fit
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/../tests/cli/test_fit_cli.sh $<TARGET_FILE:grainpile_app>)
endif()

# End-to-end test of `grainpile run`: outputs, reproducibility, configuration errors.
if(TARGET grainpile_app)
  add_test(NAME cli_run
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_run_cli.sh $<TARGET_FILE:grainpile_app>)
endif()

# The experiment mode: the two-grain example of docs/examples, and one grain at a wall.
if(TARGET grainpile_app)
  add_test(NAME cli_experiment
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_experiment_cli.sh $<TARGET_FILE:grainpile_app>)
endif()

# End-to-end test of `grainpile plot`: PNGs from short runs, tau as `grainpile fit` gives it.
if(TARGET grainpile_app)
  add_test(NAME cli_plot
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_plot_cli.sh $<TARGET_FILE:grainpile_app>)
  set_tests_properties(cli_plot PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 600)
endif()

# Kill-and-resume and torn checkpoints, for each integrator (needs bash and python3).
if(TARGET grainpile_app)
  foreach(method verlet arkode quench verlet-c arkode-c)
    add_test(NAME cli_resume_${method}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_resume_cli.sh $<TARGET_FILE:grainpile_app> ${method})
  endforeach()
  # Observation is passive: three observation settings, bitwise the same states (issue 15).
  foreach(method verlet arkode verlet-c arkode-c)
    add_test(NAME cli_passive_${method}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_passive_cli.sh $<TARGET_FILE:grainpile_app> ${method})
  endforeach()
  add_test(NAME cli_checkpoint_files
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_checkpoint_files_cli.sh $<TARGET_FILE:grainpile_app>)
  add_test(NAME cli_lock
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_lock_cli.sh $<TARGET_FILE:grainpile_app>)
  add_test(NAME cli_interrupt
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_interrupt_cli.sh $<TARGET_FILE:grainpile_app>)
  foreach(part tables files summary torn alloc)
    add_test(NAME cli_write_failures_${part}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_write_failures_cli.sh $<TARGET_FILE:grainpile_app> ${part})
  endforeach()
  foreach(part config state blowup)
    add_test(NAME cli_bad_input_${part}
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_bad_input_cli.sh $<TARGET_FILE:grainpile_app> ${part})
  endforeach()
  # Ranges that cannot wrap, extremes refused before any work (issue 18).
  add_test(NAME cli_ranges
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_ranges_cli.sh $<TARGET_FILE:grainpile_app>)
endif()

# End-to-end test of `grainpile ensemble`: the same aggregates with --jobs 1, --jobs 2 and
# under mpirun -np 2 (skipped with a message when built without MPI), resume, failures.
if(TARGET grainpile_app)
  set(GRAINPILE_TEST_MPIEXEC "")
  if(MPI_C_FOUND AND MPIEXEC_EXECUTABLE)
    set(GRAINPILE_TEST_MPIEXEC ${MPIEXEC_EXECUTABLE})
  endif()
  add_test(NAME cli_ensemble
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_ensemble_cli.sh $<TARGET_FILE:grainpile_app>
      ${GRAINPILE_TEST_MPIEXEC})
  set_tests_properties(cli_ensemble PROPERTIES TIMEOUT 600)
  add_test(NAME cli_ensemble_kill
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli/test_ensemble_kill_cli.sh $<TARGET_FILE:grainpile_app>)
endif()

# Install into a temporary prefix, move it, run and plot with the installed command away from
# the source tree, and build tests/install/downstream against it with find_package(grainpile).
if(TARGET grainpile_app)
  add_test(NAME install_downstream
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.sh ${CMAKE_SOURCE_DIR}
      ${CMAKE_BINARY_DIR} ${CMAKE_COMMAND} ${CMAKE_CXX_COMPILER} "${CMAKE_CXX_COMPILER_LAUNCHER}")
  set_tests_properties(install_downstream PROPERTIES TIMEOUT 600)
  # With the Python module: `import grainpile` from the moved prefix, by the module's interpreter.
  if(GRAINPILE_PYTHON)
    set_tests_properties(install_downstream PROPERTIES ENVIRONMENT "GRAINPILE_MODULE_PYTHON=${Python3_EXECUTABLE}")
  endif()
endif()

# The configuration schema: every key a message names is in it, and docs/keys.md is what
# `grainpile keys --markdown` prints (regenerate: grainpile keys --markdown > docs/keys.md).
if(TARGET grainpile_app)
  add_test(NAME config_message_keys
    COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_message_keys.py $<TARGET_FILE:grainpile_app> ${CMAKE_SOURCE_DIR})
  add_test(NAME config_docs_keys_current
    COMMAND bash -c "\"$0\" keys --markdown | diff -u \"$1\" - || { echo \"docs/keys.md is out of date: run grainpile keys --markdown > docs/keys.md\"; exit 1; }"
      $<TARGET_FILE:grainpile_app> ${CMAKE_SOURCE_DIR}/docs/keys.md)
endif()
