add_library(shearlab_compare
  src/profile.cpp
  src/curves.cpp
  src/report.cpp)
add_library(shearlab::compare ALIAS shearlab_compare)
target_include_directories(shearlab_compare PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(shearlab_compare PUBLIC shearlab::core shearlab::strain shearlab::dem)
# Input checksums of the report (SHA-256).
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(shearlab_compare PRIVATE OpenSSL::Crypto)
