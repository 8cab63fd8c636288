# The synthetic accuracy set is rendered at test time by the synth module
# (tests only: the piv library itself does not depend on synth).
shearlab_add_test(piv_tests
  SOURCES accuracy_test.cpp robustness_test.cpp options_test.cpp cli_test.cpp real_pair_test.cpp iteration_test.cpp extremes_test.cpp uncertainty_test.cpp auto_mask_test.cpp
          output_test.cpp export_test.cpp synthetic_set.cpp synth_images_test.cpp image_format_test.cpp
  LIBS shearlab::piv shearlab::synth shearlab::core ${OpenCV_LIBS})
target_compile_definitions(piv_tests PRIVATE SHEARLAB_TEST_GENERATED_DIR="${CMAKE_BINARY_DIR}/tests/generated")
# The .mat export is read back with libmatio's own reader.
target_link_libraries(piv_tests PRIVATE PkgConfig::MATIO)
