shearlab_add_test(strain_tests
  SOURCES affine_test.cpp shear_zone_test.cpp sequence_test.cpp dic_challenge14_test.cpp cli_test.cpp
          options_test.cpp end_to_end_test.cpp maps_test.cpp
  LIBS shearlab::strain shearlab::core ${OpenCV_LIBS})
target_link_libraries(strain_tests PRIVATE Eigen3::Eigen)
