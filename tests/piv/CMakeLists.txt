shearlab_add_test(piv_tests
  SOURCES accuracy_test.cpp robustness_test.cpp options_test.cpp cli_test.cpp export_test.cpp
  LIBS shearlab::piv shearlab::core ${OpenCV_LIBS})
if(TARGET shearlab_synth)
  # Bead images and shear bands from the synth module (tests only: the piv
  # library itself does not depend on synth).
  target_sources(piv_tests PRIVATE synth_images_test.cpp)
  target_link_libraries(piv_tests PRIVATE shearlab::synth)
endif()
# The .mat export is read back with libmatio's own reader.
target_link_libraries(piv_tests PRIVATE PkgConfig::MATIO)
