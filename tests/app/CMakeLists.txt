shearlab_add_test(app_tests
  SOURCES cli_test.cpp output_safety_test.cpp fields_test.cpp
  LIBS shearlab::core)
# fields_test reads every module's configuration through its own reader.
target_link_libraries(app_tests PRIVATE shearlab::piv shearlab::strain shearlab::synth shearlab::dem)
