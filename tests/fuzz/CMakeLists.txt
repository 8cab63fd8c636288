# The fixed fuzz corpus (corpus/, made by make_corpus.py) replayed through the
# CLI: one CTest per input.
shearlab_add_test(fuzz_tests
  SOURCES replay_test.cpp
  LIBS shearlab::core)
# The tests are listed from the corpus when the binary is built: an input
# added or changed rebuilds it, so the list stays current.
file(GLOB_RECURSE fuzz_corpus CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/*)
set_property(SOURCE replay_test.cpp APPEND PROPERTY OBJECT_DEPENDS ${fuzz_corpus})
