shearlab_add_test(compare_tests
  SOURCES profile_test.cpp curves_test.cpp report_test.cpp
  LIBS shearlab::compare
  # Two quick DEM runs, their renders and PIV: about 40 s in Release, left
  # to the Release run (the sanitizer run takes ctest -LE long).
  LONG CompareReport.*)
# report_test reads the screenshot's pixels.
target_link_libraries(compare_tests PRIVATE ${OpenCV_LIBS})
