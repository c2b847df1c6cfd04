chutelab_add_test(validate_tests
  SOURCES
    compare_test.cpp
    frictionless_particle_test.cpp
    inputs_test.cpp
  DEPS chutelab::validate chutelab::core
)
