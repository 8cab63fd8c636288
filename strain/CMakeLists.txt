add_library(shearlab_strain
  src/options.cpp
  src/strain.cpp
  src/shear_zone.cpp
  src/output.cpp
  src/xdmf.cpp)
add_library(shearlab::strain ALIAS shearlab_strain)
target_include_directories(shearlab_strain PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(shearlab_strain PUBLIC shearlab::core PRIVATE OpenMP::OpenMP_CXX)
