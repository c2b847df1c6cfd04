chutelab_add_test(piv_tests
  SOURCES
    accuracy_test.cpp
    uncertainty_test.cpp
    correlation_test.cpp
    deform_test.cpp
    mask_test.cpp
    options_test.cpp
    preprocess_test.cpp
    sequence_test.cpp
    validation_test.cpp
  DEPS chutelab::piv
)
