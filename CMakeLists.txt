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

# Warnings are part of the contract: zero with -Wall -Wextra.
add_compile_options(-Wall -Wextra)
if(SHEARLAB_NATIVE)
  add_compile_options(-march=native)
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
