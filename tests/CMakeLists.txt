# One GoogleTest executable per module; tests are registered with CTest by
# gtest_discover_tests so `ctest` lists each behaviour by name.
include(GoogleTest)

add_library(shearlab_test_util STATIC test_util.cpp)
target_compile_definitions(shearlab_test_util PRIVATE
  SHEARLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SHEARLAB_CLI="$<TARGET_FILE:shearlab>")

# shearlab_add_test(<name> SOURCES <files...> LIBS <targets...> [LONG <gtest patterns...>])
# LONG names the tests labelled `long` (ctest -LE long leaves them out: the
# sanitizer run, scripts/sanitize.sh).
function(shearlab_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS;LONG" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} shearlab_test_util GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    SHEARLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    SHEARLAB_CLI="$<TARGET_FILE:shearlab>")
  add_dependencies(${name} shearlab)
  if(SHEARLAB_SANITIZE)
    # The tests' own code does little work: unoptimised, it compiles twice as
    # fast; the libraries they call stay optimised.
    target_compile_options(${name} PRIVATE -O0)
  endif()
  if(T_LONG)
    string(JOIN ":" long ${T_LONG})
    gtest_discover_tests(${name} TEST_FILTER "${long}" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600 LABELS long)
    gtest_discover_tests(${name} TEST_FILTER "-${long}" DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endfunction()

foreach(m core synth piv strain dem compare app fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
  endif()
endforeach()
