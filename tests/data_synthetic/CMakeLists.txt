chutelab_add_test(data_synthetic_tests
  SOURCES
    calibration_plate_test.cpp
    piv_truth_test.cpp
    ptv_scene_test.cpp
    render_test.cpp
  DEPS chutelab::data_synthetic chutelab::piv
)
# The shipped rig case is itself under test (its cameras must cover the chute).
target_compile_definitions(data_synthetic_tests PRIVATE
  CHUTELAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
