shearlab_add_test(core_tests
  SOURCES json_options_test.cpp fields_test.cpp hdf5_test.cpp fs_test.cpp csv_test.cpp
  LIBS shearlab::core)
target_sources(core_tests PRIVATE piv_file_test.cpp)
target_sources(core_tests PRIVATE plot_test.cpp)
target_link_libraries(core_tests PRIVATE ${OpenCV_LIBS})
target_sources(core_tests PRIVATE full_disk_test.cpp)
