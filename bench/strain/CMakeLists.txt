add_executable(bench_strain bench_strain.cpp)
target_link_libraries(bench_strain PRIVATE shearlab::strain shearlab::core OpenMP::OpenMP_CXX)
if(TARGET shearlab_synth)
  target_link_libraries(bench_strain PRIVATE shearlab::piv shearlab::synth)
  target_compile_definitions(bench_strain PRIVATE SHEARLAB_HAVE_SYNTH=1
    SHEARLAB_TEST_DATA_DIR="${CMAKE_SOURCE_DIR}/tests/data")
endif()
