shearlab_add_test(dem_tests
  SOURCES physics_test.cpp chain_test.cpp input_test.cpp run_test.cpp chain_growth_test.cpp
  LIBS shearlab::dem)
