shearlab_add_test(compare_tests
  SOURCES profile_test.cpp
  LIBS shearlab::compare)
