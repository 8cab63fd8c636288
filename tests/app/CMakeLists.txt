shearlab_add_test(app_tests
  SOURCES cli_test.cpp full_disk_test.cpp
  LIBS shearlab::core)
