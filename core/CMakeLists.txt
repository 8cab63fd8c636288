add_library(shearlab_core
  src/error.cpp
  src/json_options.cpp
  src/fields.cpp
  src/memory.cpp
  src/hdf5.cpp
  src/progress.cpp
  src/fs.cpp
  src/csv.cpp
  src/plot.cpp
  src/field.cpp
  src/image_io.cpp
  src/piv_file.cpp
  src/xdmf.cpp)
add_library(shearlab::core ALIAS shearlab_core)
# Figures (src/plot.cpp): PLplot's C++ binding; its cairo drivers write PNG and SVG.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot-c++ plplot)
target_include_directories(shearlab_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_definitions(shearlab_core PRIVATE
  SHEARLAB_VERSION_STRING="${PROJECT_VERSION}+${SHEARLAB_GIT_VERSION}")
target_link_libraries(shearlab_core
  PUBLIC nlohmann_json::nlohmann_json Eigen3::Eigen
  PRIVATE ${OpenCV_LIBS} HDF5::HDF5 PkgConfig::PLPLOT)
