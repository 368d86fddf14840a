# Validation cases (validation/README.md): one executable per case, each with a --quick mode
# registered with ctest under the label "validation"; run_all.sh runs the full mode.

add_library(grainpile_validation_support STATIC validation_support.cpp gsl_reference.cpp)
target_link_libraries(grainpile_validation_support PUBLIC grainpile PRIVATE GSL::gsl)
target_include_directories(grainpile_validation_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

set(GRAINPILE_VALIDATION_CASES reference_crosscheck work_precision energy_drift model_b_damping fit_coverage)

foreach(case IN LISTS GRAINPILE_VALIDATION_CASES)
  add_executable(${case} ${case}.cpp)
  target_link_libraries(${case} PRIVATE grainpile_validation_support)
  add_test(NAME validation_${case} COMMAND ${case} --quick)
  set_tests_properties(validation_${case} PROPERTIES LABELS validation TIMEOUT 120)
endforeach()

# The statistics study's quick check (statistics_quick.py): the preparation map's findings
# that must hold, on the study pile with short tilts; needs the grainpile executable.
add_test(NAME validation_statistics COMMAND python3 ${CMAKE_CURRENT_SOURCE_DIR}/statistics_quick.py ${PROJECT_BINARY_DIR})
set_tests_properties(validation_statistics PROPERTIES LABELS validation TIMEOUT 300)

# Kill trials (kill_trials.py): the short version, two runs (Verlet, ARKODE) each killed with
# SIGKILL at a random moment and again while resuming, each finished run compared with the
# uninterrupted one bit for bit. The full version (32 runs and the ensemble) is run by hand:
# validation/kill_trials.py build/grainpile (validation/README.md).
if(TARGET grainpile_app)
  add_test(NAME validation_kill_trials_short
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/kill_trials.py $<TARGET_FILE:grainpile_app>
      --trials 1 --cases verlet,arkode --ensemble-trials 0 --double 1.0)
  set_tests_properties(validation_kill_trials_short PROPERTIES LABELS validation TIMEOUT 300)
endif()

# The paper's table (paper_table.py): end to end on two tiny quick ensembles (models A and B,
# 2 seeds, Verlet) made by the test; checks that every cell has its row for each integrator,
# with a verdict, and that the provenance and the figures are there (paper_table_check.py).
if(TARGET grainpile_app)
  add_test(NAME validation_paper_table
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/paper_table_check.py $<TARGET_FILE_DIR:grainpile_app>)
  set_tests_properties(validation_paper_table PROPERTIES LABELS validation TIMEOUT 300)
endif()
