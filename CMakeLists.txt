cmake_minimum_required(VERSION 3.22)
project(vrl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(VRL_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(VRL_BUILD_TESTS "Build the tests" ON)
option(VRL_BUILD_BENCH "Build the benchmarks" ON)
set(VRL_MARCH "" CACHE STRING "-march for every vrl target: empty = the compiler's baseline (x86-64); native, x86-64-v3, ... Results are the same in every build (docs/performance.md)")
option(VRL_FUZZ "Build the libFuzzer targets (clang)" OFF)
option(VRL_PYTHON "Build the Python module vrl (python/) when Debian's pybind11 is found" ON)

# one compiler run per batch of a target's files for the targets whose files share heavy
# headers (CLI11, nlohmann/json, GoogleTest, protobuf): they are parsed, and their inline code
# generated, once per batch instead of once per file (the command-line tool compiles in a sixth
# of the CPU time). Not for the libraries with the physics and the learner's arithmetic.
option(VRL_UNITY_BUILD "Compile the command-line tool and the heavier tests in batches (CMake unity build)" ON)
function(vrl_unity target)
  if(VRL_UNITY_BUILD)
    set_target_properties(${target} PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  endif()
endfunction()

# warnings on; -ffast-math stays out (it breaks the NaN checks)
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
# the same seed gives the same bytes whatever the ISA: no a*b+c contracted into an FMA that
# only some builds would make
add_compile_options(-ffp-contract=off)
if(VRL_MARCH)
  add_compile_options(-march=${VRL_MARCH})
endif()
# the build's ISA, recorded in every run's summary.json
set(VRL_BUILD_FLAGS "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, -march=${VRL_MARCH}, -ffp-contract=off")
if(NOT VRL_MARCH)
  set(VRL_BUILD_FLAGS "${CMAKE_CXX_COMPILER_ID} ${CMAKE_CXX_COMPILER_VERSION}, -march=(baseline), -ffp-contract=off")
endif()
if(VRL_SANITIZE)
  string(APPEND VRL_BUILD_FLAGS ", -fsanitize=address,undefined")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(tomlplusplus REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(mujoco REQUIRED)
find_package(Threads REQUIRED)
find_package(Protobuf REQUIRED)
find_package(cppzmq REQUIRED)
# SLEEF's deterministic scalar functions: the same bits on every CPU, FMA or not (core)
find_package(PkgConfig REQUIRED)
pkg_check_modules(SLEEF REQUIRED IMPORTED_TARGET sleef)

# The static libraries go into shared objects too (the Python module, a lab's hardware plugin);
# without interposition the code is as fast as the executables' (and computes the same: only the
# relocations differ)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  add_compile_options(-fno-semantic-interposition)
endif()

# The Python module (python/), with Debian's interpreter unless told otherwise: the python3 first
# on a PATH may be one without Debian's numpy and pybind11. Not in the sanitizer build: an ASan
# extension needs libasan preloaded into an uninstrumented interpreter, whose own allocations
# LeakSanitizer then reports; the libraries it binds are covered there by their own tests.
set(VRL_WITH_PYTHON OFF)
if(VRL_PYTHON AND NOT VRL_SANITIZE AND NOT VRL_FUZZ)
  if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python3_EXECUTABLE /usr/bin/python3)
  endif()
  find_package(Python3 COMPONENTS Interpreter Development.Module)
  if(Python3_FOUND)
    find_package(pybind11 CONFIG QUIET)
  endif()
  if(pybind11_FOUND)
    set(VRL_WITH_PYTHON ON)
  else()
    message(STATUS "pybind11 or Python3 development files not found: the Python module is not built")
  endif()
endif()

if(VRL_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()

# one line per test: vrl_test(name [UNITY] source... LIBS lib...)
function(vrl_test name)
  if(NOT VRL_BUILD_TESTS)
    return()
  endif()
  cmake_parse_arguments(T "UNITY" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  if(T_UNITY)
    vrl_unity(${name})
  endif()
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE VRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES ENVIRONMENT "VRL_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endfunction()

add_subdirectory(src/vrl)
add_subdirectory(apps)
include(cmake/install.cmake)
include(cmake/package.cmake)
if(VRL_BUILD_TESTS AND VRL_WITH_PYTHON)
  # the installed package on its own, the trees hidden (needs root, as CI runs, for the mount namespace)
  add_test(NAME install.prefix COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/test/install_test.sh ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  set_tests_properties(install.prefix PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77)
  # the .deb, installed with apt and removed again (root; skipped when a vrl package is installed)
  add_test(NAME install.deb COMMAND bash ${PROJECT_SOURCE_DIR}/cmake/test/deb_test.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(install.deb PROPERTIES TIMEOUT 900 SKIP_RETURN_CODE 77 RUN_SERIAL TRUE)
endif()
if(VRL_WITH_PYTHON)
  add_subdirectory(python)
endif()
if(VRL_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()

# A lab's hardware plugins kept in their own trees, built with this vrl's compiler, flags and
# libraries (the loader refuses any other): -DVRL_PLUGIN_DIRS="/lab/arm-plugin;/lab/tracker-plugin".
# Each folder's CMakeLists.txt adds a MODULE library linking vrl::experiment (docs/hardware.md 3b).
set(VRL_PLUGIN_DIRS "" CACHE STRING "folders of hardware plugins to build with vrl")
foreach(_dir ${VRL_PLUGIN_DIRS})
  get_filename_component(_name "${_dir}" NAME)
  add_subdirectory("${_dir}" "${PROJECT_BINARY_DIR}/plugins/${_name}")
endforeach()
