shearlab_add_test(synth_tests
  SOURCES field_test.cpp render_test.cpp scene_test.cpp cli_test.cpp config_test.cpp
  LIBS shearlab::synth shearlab::core ${OpenCV_LIBS})
