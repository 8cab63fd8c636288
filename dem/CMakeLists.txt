add_library(shearlab_dem
  src/scene.cpp
  src/engine.cpp
  src/records.cpp
  src/neighbor_list.cpp
  src/wall_set.cpp
  src/chain_links.cpp
  src/run.cpp
  src/run_file.cpp
  src/chain_growth.cpp
  src/direct_shear/options.cpp
  src/direct_shear/geometry.cpp
  src/direct_shear/protocol.cpp
  src/direct_shear/rig.cpp
  src/direct_shear/series.cpp
  src/direct_shear/run.cpp
  src/direct_shear/wall_record.cpp
  src/repose/options.cpp
  src/repose/heap.cpp
  src/repose/run.cpp
  src/calibrate.cpp
  src/wall/view.cpp
  src/wall/render.cpp
  src/wall/truth.cpp
  src/sweep.cpp
  src/analyze/measures.cpp
  src/analyze/run.cpp
  src/analyze/figures.cpp
  src/analyze/sweep_analysis.cpp)
add_library(shearlab::dem ALIAS shearlab_dem)
target_include_directories(shearlab_dem PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(shearlab_dem PUBLIC shearlab::core PRIVATE OpenMP::OpenMP_CXX)
# sqrt without errno handling in the contact kernels (no behaviour change for valid inputs).
# -ffp-contract=off: no a * b + c fused into an FMA, so the baseline, the AVX2
# pair kernel and a -march=native build give the same bits (the goldens).
# -fno-trapping-math: the contact laws' selects may evaluate a division whose
# lane is then discarded; without it GCC keeps them as branches and the pair
# law (pair_batch.hpp) does not vectorise. No value changes (no FP traps are
# enabled anywhere).
target_compile_options(shearlab_dem PRIVATE -fno-math-errno -fno-trapping-math -fno-tree-slp-vectorize
                                            -ffp-contract=off)
