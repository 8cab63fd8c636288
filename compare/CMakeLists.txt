add_library(shearlab_compare
  src/profile.cpp)
add_library(shearlab::compare ALIAS shearlab_compare)
target_include_directories(shearlab_compare PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(shearlab_compare PUBLIC shearlab::core shearlab::strain shearlab::dem)
