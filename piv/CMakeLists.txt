add_library(shearlab_piv
  src/accuracy.cpp
  src/options.cpp
  src/image.cpp
  src/mask.cpp
  src/correlate.cpp
  src/warp.cpp
  src/engine.cpp
  src/output.cpp
  src/batch.cpp
  src/pivlab_mat.cpp)
add_library(shearlab::piv ALIAS shearlab_piv)
target_include_directories(shearlab_piv PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(shearlab_piv
  PUBLIC shearlab::core
  PRIVATE ${OpenCV_LIBS} PkgConfig::FFTW3F PkgConfig::MATIO OpenMP::OpenMP_CXX)
