chutelab_add_test(data_synthetic_tests
  SOURCES
    calibration_plate_test.cpp
    render_test.cpp
  DEPS chutelab::data_synthetic
)
