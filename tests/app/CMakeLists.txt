shearlab_add_test(app_tests
  SOURCES cli_test.cpp output_safety_test.cpp output_check_test.cpp
  LIBS shearlab::core)
