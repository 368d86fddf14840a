# The Python module `grainpile` (docs/python.md): the extension _grainpile (pybind11, over the
# libraries grainpile and grainpile_cli) and the package python/grainpile/, laid out in
# BUILD/python/grainpile/ so that PYTHONPATH=BUILD/python imports it from the build tree.
file(GLOB GRAINPILE_PYTHON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
# NO_EXTRAS: no link-time optimisation (a serial LTO link of minutes on the shared machines).
pybind11_add_module(_grainpile MODULE NO_EXTRAS ${GRAINPILE_PYTHON_SOURCES})
target_link_libraries(_grainpile PRIVATE grainpile_cli)
# Only what the module uses is linked (grainpile_cli carries MPI for `grainpile ensemble`).
target_link_options(_grainpile PRIVATE -Wl,--as-needed)
set(GRAINPILE_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python)
set_target_properties(_grainpile PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${GRAINPILE_PYTHON_BUILD_DIR}/grainpile)

file(GLOB GRAINPILE_PYTHON_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/grainpile/*.py)
set(GRAINPILE_PYTHON_COPIES "")
foreach(f ${GRAINPILE_PYTHON_FILES})
  get_filename_component(name ${f} NAME)
  add_custom_command(OUTPUT ${GRAINPILE_PYTHON_BUILD_DIR}/grainpile/${name}
    COMMAND ${CMAKE_COMMAND} -E copy ${f} ${GRAINPILE_PYTHON_BUILD_DIR}/grainpile/${name}
    DEPENDS ${f})
  list(APPEND GRAINPILE_PYTHON_COPIES ${GRAINPILE_PYTHON_BUILD_DIR}/grainpile/${name})
endforeach()
add_custom_target(grainpile_python ALL DEPENDS ${GRAINPILE_PYTHON_COPIES} _grainpile)

# Installed into the prefix's Python path: lib/pythonX.Y/dist-packages on Debian (on the path
# of Debian's interpreter for the prefix /usr/local), else lib/pythonX.Y/site-packages.
if(NOT DEFINED GRAINPILE_PYTHON_INSTALL_DIR)
  execute_process(COMMAND ${Python3_EXECUTABLE} -c
    "import sysconfig; print('dist-packages' if 'deb_system' in sysconfig.get_scheme_names() else 'site-packages')"
    OUTPUT_VARIABLE GRAINPILE_PYTHON_PACKAGES_NAME OUTPUT_STRIP_TRAILING_WHITESPACE)
  set(GRAINPILE_PYTHON_INSTALL_DIR
    lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/${GRAINPILE_PYTHON_PACKAGES_NAME}
    CACHE STRING "Where `cmake --install` puts the Python package, relative to the prefix")
endif()
install(TARGETS _grainpile LIBRARY DESTINATION ${GRAINPILE_PYTHON_INSTALL_DIR}/grainpile)
install(FILES ${GRAINPILE_PYTHON_FILES} DESTINATION ${GRAINPILE_PYTHON_INSTALL_DIR}/grainpile)
message(STATUS "Python module: built for ${Python3_EXECUTABLE} (Python ${Python3_VERSION}, NumPy ${Python3_NumPy_VERSION}), "
               "installed into PREFIX/${GRAINPILE_PYTHON_INSTALL_DIR}")

# Tests: one ctest per pytest file, run by the interpreter the module was built for, against
# the build tree's package and the grainpile command built with it.
if(GRAINPILE_BUILD_TESTS)
  set(GRAINPILE_PYTHON_TEST_ENV
    "PYTHONPATH=${GRAINPILE_PYTHON_BUILD_DIR}" "PYTHONDONTWRITEBYTECODE=1"
    "GRAINPILE_BIN=$<TARGET_FILE:grainpile_app>")
  add_test(NAME python_import
    COMMAND ${Python3_EXECUTABLE} -c "import grainpile, sys; print(grainpile.__file__, grainpile.__version__); sys.exit(not grainpile.__file__.startswith('${GRAINPILE_PYTHON_BUILD_DIR}/'))")
  set_tests_properties(python_import PROPERTIES ENVIRONMENT "${GRAINPILE_PYTHON_TEST_ENV}")
  file(GLOB GRAINPILE_PYTHON_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${GRAINPILE_PYTHON_TESTS})
    get_filename_component(name ${t} NAME_WE)
    string(REGEX REPLACE "^test_" "" name ${name})
    add_test(NAME python_${name}
      COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_${name} PROPERTIES ENVIRONMENT "${GRAINPILE_PYTHON_TEST_ENV}" TIMEOUT 600)
  endforeach()
  # The examples, small (their --full size is the paper's pile): each writes its figure.
  foreach(example work_precision onset_detection)
    add_test(NAME python_example_${example}
      COMMAND ${Python3_EXECUTABLE} ${CMAKE_SOURCE_DIR}/examples/${example}.py
        --out ${CMAKE_BINARY_DIR}/examples/${example}.png)
    set_tests_properties(python_example_${example} PROPERTIES ENVIRONMENT "${GRAINPILE_PYTHON_TEST_ENV};MPLBACKEND=Agg"
      TIMEOUT 600)
  endforeach()
endif()
