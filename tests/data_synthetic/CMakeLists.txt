chutelab_add_test(data_synthetic_tests
  SOURCES
    render_test.cpp
  DEPS chutelab::data_synthetic
)
