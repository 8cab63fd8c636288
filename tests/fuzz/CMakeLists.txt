# The fixed fuzz corpus (corpus/, made by make_corpus.py) replayed through the
# CLI: one CTest per input.
shearlab_add_test(fuzz_tests
  SOURCES replay_test.cpp
  LIBS shearlab::core)
