add_library(shearlab_synth
  src/field.cpp
  src/scene.cpp
  src/render.cpp
  src/config.cpp
  src/write.cpp)
add_library(shearlab::synth ALIAS shearlab_synth)
target_include_directories(shearlab_synth PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(shearlab_synth
  PUBLIC shearlab::core
  PRIVATE ${OpenCV_LIBS})
