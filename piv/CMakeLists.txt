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
# The warp runs on 4, 8 or 16 lanes by the CPU (warp.cpp): without fused
# multiply-adds, which AVX-512 would allow, every width gives the same bits.
set_source_files_properties(src/warp.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
