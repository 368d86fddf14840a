# Writes the version header with the git revision of the source tree as it is now; run at
# every build (target grainpile_version), so that the revision in the outputs is the one the
# binary was built from, not the one of the last configure. configure_file rewrites the
# header only when its text changes, so an unchanged revision recompiles nothing.
# Inputs: SOURCE_DIR, OUTPUT, PROJECT_VERSION.
execute_process(COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${SOURCE_DIR} OUTPUT_VARIABLE GRAINPILE_GIT_DESCRIBE
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT GRAINPILE_GIT_DESCRIBE)
  set(GRAINPILE_GIT_DESCRIBE "unknown")
endif()
configure_file(${SOURCE_DIR}/cmake/version.hpp.in ${OUTPUT} @ONLY)
