add_executable(bench_strain bench_strain.cpp)
target_link_libraries(bench_strain PRIVATE shearlab::strain shearlab::core OpenMP::OpenMP_CXX)
