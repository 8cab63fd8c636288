cmake_minimum_required(VERSION 3.18)
project(shearlab VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SHEARLAB_BUILD_TESTS "Build the GoogleTest suite" ON)
option(SHEARLAB_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(SHEARLAB_NATIVE "Optimise for the build machine (-march=native)" OFF)
option(SHEARLAB_SANITIZE "Instrument with AddressSanitizer, UndefinedBehaviorSanitizer and LeakSanitizer (CI's second build)" OFF)

# Warnings are part of the contract: zero with -Wall -Wextra.
add_compile_options(-Wall -Wextra)
if(SHEARLAB_NATIVE)
  add_compile_options(-march=native)
endif()
if(SHEARLAB_SANITIZE)
  # Any undefined behaviour stops the program (a test fails) instead of a
  # line in a log nobody reads; frame pointers give readable stacks. -O1 -g1
  # (after the build type's flags, so they win): half the compile time of
  # -O2 -g, with file and line in every report.
  # -Wno-maybe-uninitialized: GCC 12 with ASan reports false ones inside
  # libstdc++'s std::regex (GCC bug 105616); the Release build keeps it.
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
                      -O1 -g1 -Wno-maybe-uninitialized)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(nlohmann_json 3.9 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
# PIVlab-compatible .mat export (piv) and its test reader.
pkg_check_modules(MATIO REQUIRED IMPORTED_TARGET matio)

# Code version recorded in every output file.
execute_process(
  COMMAND git describe --always --dirty --tags
  WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
  OUTPUT_VARIABLE SHEARLAB_GIT_VERSION
  OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT SHEARLAB_GIT_VERSION)
  set(SHEARLAB_GIT_VERSION "unknown")
endif()

# Modules, in dependency order: core <- synth, piv, strain, dem <- compare <- app.
foreach(m core synth piv strain dem compare)
  if(EXISTS ${CMAKE_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
  endif()
endforeach()
add_subdirectory(app)

if(SHEARLAB_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(SHEARLAB_BUILD_BENCH AND EXISTS ${CMAKE_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
