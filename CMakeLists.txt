cmake_minimum_required(VERSION 3.25)
project(grainpile VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(GRAINPILE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GRAINPILE_BUILD_TESTS "Build the Catch2 tests" ON)
option(GRAINPILE_FUZZ "Build the libFuzzer targets in fuzz/ with ASan and UBSan (clang only)" OFF)

find_package(SUNDIALS 6.4 REQUIRED COMPONENTS arkode nvecserial)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GSL 2.7 REQUIRED)
# toml++ (libtomlplusplus-dev) reads the configuration. Its header-only form is compiled into
# apps/config_toml.cpp, so the package's shared library (tomlplusplus::tomlplusplus, built with
# TOML_HEADER_ONLY=0) is not linked: the fuzz build instruments the parser with the rest.
find_package(tomlplusplus 3.3 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
# Optional: `grainpile ensemble` spreads members over MPI ranks when built with MPI.
option(GRAINPILE_MPI "Build `grainpile ensemble` with MPI support when MPI is found" ON)
if(GRAINPILE_MPI)
  find_package(MPI COMPONENTS C)
endif()

add_compile_options(-Wall -Wextra)
if(GRAINPILE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

if(GRAINPILE_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GRAINPILE_FUZZ needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14)")
  endif()
  # Coverage for libFuzzer everywhere; the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined -g)
  add_link_options(-fsanitize=address,undefined)
endif()

# Version string recorded in every output: written at configure time and again at every
# build (the revision of the tree being built; cmake/write_version.cmake).
set(GRAINPILE_VERSION_HEADER ${CMAKE_BINARY_DIR}/generated/grainpile/version.hpp)
set(GRAINPILE_WRITE_VERSION ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR}
    -DOUTPUT=${GRAINPILE_VERSION_HEADER} -DPROJECT_VERSION=${PROJECT_VERSION}
    -P ${CMAKE_SOURCE_DIR}/cmake/write_version.cmake)
execute_process(COMMAND ${GRAINPILE_WRITE_VERSION})
add_custom_target(grainpile_version COMMAND ${GRAINPILE_WRITE_VERSION}
  BYPRODUCTS ${GRAINPILE_VERSION_HEADER} COMMENT "grainpile: the git revision for the outputs")

file(GLOB_RECURSE GRAINPILE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/*.cpp)
add_library(grainpile STATIC ${GRAINPILE_SOURCES})
add_dependencies(grainpile grainpile_version)
target_include_directories(grainpile PUBLIC
  $<BUILD_INTERFACE:${CMAKE_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${CMAKE_BINARY_DIR}/generated>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Flags that let the force loops vectorise without changing any result:
# -fopenmp-simd: the `omp simd` loop hints only (no OpenMP runtime); -fno-math-errno: sqrt
# need not set errno (never read); -fno-trapping-math: selects may evaluate both sides (no
# floating-point traps are enabled). -ffp-contract=off: no fused multiply-add, so results
# do not depend on the instruction set.
target_compile_options(grainpile PRIVATE -fopenmp-simd -fno-math-errno -fno-trapping-math
  -ffp-contract=off)
target_link_libraries(grainpile
  PUBLIC Eigen3::Eigen
  PRIVATE SUNDIALS::arkode SUNDIALS::nvecserial GSL::gsl)
# An instrumented library needs the sanitizer runtimes in whatever links it, the installed
# package's users included.
if(GRAINPILE_SANITIZE OR GRAINPILE_FUZZ)
  target_link_options(grainpile INTERFACE -fsanitize=address,undefined)
endif()
# integrator.threads = 2: the Verlet integrator's helper thread (src/integrate/helper_thread.hpp).
find_package(Threads REQUIRED)
target_link_libraries(grainpile PRIVATE Threads::Threads)

# The command's pieces (configuration, subcommands, run-directory I/O) are a library of their
# own, so that tests/unit/apps can test what apps/ decides; grainpile.cpp is only main().
file(GLOB GRAINPILE_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/apps/*.cpp)
list(REMOVE_ITEM GRAINPILE_CLI_SOURCES ${CMAKE_SOURCE_DIR}/apps/grainpile.cpp)
add_library(grainpile_cli STATIC ${GRAINPILE_CLI_SOURCES})
target_include_directories(grainpile_cli PUBLIC ${CMAKE_SOURCE_DIR}/apps)
target_link_libraries(grainpile_cli PUBLIC grainpile
  nlohmann_json::nlohmann_json CLI11::CLI11)
# `grainpile plot` and `ensemble --plot` find their scripts (apps/plot_script.hpp) in the
# installed share/grainpile/ relative to the binary, else in the source tree's validation/.
set(GRAINPILE_INSTALL_DATADIR ${CMAKE_INSTALL_DATADIR}/grainpile)
file(RELATIVE_PATH GRAINPILE_SCRIPT_DIR_FROM_BIN
  ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_FULL_DATADIR}/grainpile)
target_compile_definitions(grainpile_cli PRIVATE
  GRAINPILE_INSTALL_SCRIPT_DIR="${GRAINPILE_SCRIPT_DIR_FROM_BIN}"
  GRAINPILE_SCRIPT_SOURCE_DIR="${CMAKE_SOURCE_DIR}/validation")
if(MPI_C_FOUND)
  target_link_libraries(grainpile_cli PUBLIC MPI::MPI_C)
  target_compile_definitions(grainpile_cli PUBLIC GRAINPILE_WITH_MPI)
  message(STATUS "grainpile ensemble: MPI support (MPI ${MPI_C_VERSION})")
else()
  message(STATUS "grainpile ensemble: no MPI support (MPI not found or GRAINPILE_MPI=OFF)")
endif()

add_executable(grainpile_app ${CMAKE_SOURCE_DIR}/apps/grainpile.cpp)
set_target_properties(grainpile_app PROPERTIES OUTPUT_NAME grainpile)
target_link_libraries(grainpile_app PRIVATE grainpile_cli)

# cmake --install build --prefix P: the command, its plot scripts, the library, its headers
# and a CMake package (find_package(grainpile) gives grainpile::grainpile); docs/install.md.
install(TARGETS grainpile_app RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The scripts the command runs, and what they import.
install(FILES
  ${CMAKE_SOURCE_DIR}/validation/plot_run.py
  ${CMAKE_SOURCE_DIR}/validation/plot_ensemble.py
  ${CMAKE_SOURCE_DIR}/validation/plot_common.py
  DESTINATION ${GRAINPILE_INSTALL_DATADIR})
install(TARGETS grainpile EXPORT grainpileTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
  INCLUDES DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(DIRECTORY ${CMAKE_SOURCE_DIR}/include/grainpile DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(FILES ${CMAKE_BINARY_DIR}/generated/grainpile/version.hpp
  DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/grainpile)
set(GRAINPILE_INSTALL_CMAKEDIR ${CMAKE_INSTALL_LIBDIR}/cmake/grainpile)
install(EXPORT grainpileTargets NAMESPACE grainpile:: FILE grainpileTargets.cmake
  DESTINATION ${GRAINPILE_INSTALL_CMAKEDIR})
configure_package_config_file(${CMAKE_SOURCE_DIR}/cmake/grainpileConfig.cmake.in
  ${CMAKE_BINARY_DIR}/grainpileConfig.cmake INSTALL_DESTINATION ${GRAINPILE_INSTALL_CMAKEDIR})
# 0.x: a new minor version may change the interface.
write_basic_package_version_file(${CMAKE_BINARY_DIR}/grainpileConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_BINARY_DIR}/grainpileConfig.cmake
  ${CMAKE_BINARY_DIR}/grainpileConfigVersion.cmake DESTINATION ${GRAINPILE_INSTALL_CMAKEDIR})

# Optional: the Python module `grainpile` (python/, docs/python.md), built with pybind11 for
# one named interpreter (default Debian's /usr/bin/python3, not whatever python3 comes first on
# the PATH) with its NumPy. ON when pybind11 and that interpreter's headers and NumPy are found.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "The Python interpreter the module is built for and tested with")
endif()
find_package(Python3 3.8 QUIET COMPONENTS Interpreter Development.Module NumPy)
set(GRAINPILE_PYTHON_DEFAULT OFF)
if(Python3_FOUND)
  find_package(pybind11 2.6 CONFIG QUIET)
  if(pybind11_FOUND)
    set(GRAINPILE_PYTHON_DEFAULT ON)
  endif()
endif()
option(GRAINPILE_PYTHON "Build the Python module (python/) when pybind11 is found" ${GRAINPILE_PYTHON_DEFAULT})
if(GRAINPILE_PYTHON)
  if(NOT Python3_FOUND OR NOT pybind11_FOUND)
    message(FATAL_ERROR "GRAINPILE_PYTHON needs pybind11 and ${Python3_EXECUTABLE} with its headers and NumPy "
                        "(Debian: pybind11-dev python3-dev python3-numpy)")
  endif()
  # The module links both libraries into a shared object.
  set_target_properties(grainpile grainpile_cli PROPERTIES POSITION_INDEPENDENT_CODE ON)
else()
  message(STATUS "Python module: not built (GRAINPILE_PYTHON=OFF; its default is ON when pybind11 and "
                 "${Python3_EXECUTABLE} with its headers and NumPy are found)")
endif()

if(GRAINPILE_FUZZ)
  add_subdirectory(fuzz)
endif()

# Benchmarks: optional, built only if Google Benchmark is installed, never run by ctest.
find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
else()
  message(STATUS "Google Benchmark not found: bench/ is not built")
endif()

if(GRAINPILE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
  if(EXISTS ${CMAKE_SOURCE_DIR}/validation/CMakeLists.txt)
    add_subdirectory(validation)
  endif()
endif()

# After the tests: python/ registers its pytest files and examples with ctest.
if(GRAINPILE_PYTHON)
  add_subdirectory(python)
endif()
