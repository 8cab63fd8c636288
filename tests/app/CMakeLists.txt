shearlab_add_test(app_tests
  SOURCES cli_test.cpp output_safety_test.cpp output_check_test.cpp fields_test.cpp
  LIBS shearlab::core)
# fields_test reads every module's configuration through its own reader.
target_link_libraries(app_tests PRIVATE shearlab::piv shearlab::strain shearlab::synth shearlab::dem shearlab::compare)
# A full disk without root: a preloaded write(2) that fails (tests/fault).
# Never instrumented: a sanitizer runtime in a preloaded library would be
# loaded before the program's own.
add_library(shearlab_fail_writes MODULE ${CMAKE_SOURCE_DIR}/tests/fault/fail_writes.c)
set_property(TARGET shearlab_fail_writes PROPERTY COMPILE_OPTIONS -Wall -Wextra)
set_property(TARGET shearlab_fail_writes PROPERTY LINK_OPTIONS "")
target_link_libraries(shearlab_fail_writes PRIVATE ${CMAKE_DL_LIBS})
add_dependencies(app_tests shearlab_fail_writes)
target_compile_definitions(app_tests PRIVATE SHEARLAB_FAIL_WRITES_LIB="$<TARGET_FILE:shearlab_fail_writes>")
