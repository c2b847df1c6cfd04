chutelab_add_test(piv_tests
  SOURCES
    accuracy_test.cpp
  DEPS chutelab::piv
)
