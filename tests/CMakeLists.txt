# One GoogleTest executable per module; tests are registered with CTest by
# gtest_discover_tests so `ctest` lists each behaviour by name.
include(GoogleTest)

add_library(shearlab_test_util STATIC test_util.cpp)
target_compile_definitions(shearlab_test_util PRIVATE
  SHEARLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  SHEARLAB_CLI="$<TARGET_FILE:shearlab>")

# shearlab_add_test(<name> SOURCES <files...> LIBS <targets...>)
function(shearlab_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} shearlab_test_util GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_compile_definitions(${name} PRIVATE
    SHEARLAB_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    SHEARLAB_CLI="$<TARGET_FILE:shearlab>")
  add_dependencies(${name} shearlab)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

foreach(m core synth piv strain dem app fuzz)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${m}/CMakeLists.txt)
    add_subdirectory(${m})
  endif()
endforeach()
