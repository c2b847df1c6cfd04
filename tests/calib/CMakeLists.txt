chutelab_add_test(calib_tests
  SOURCES
    acceptance_test.cpp
    dots_test.cpp
    fits_test.cpp
  DEPS chutelab::calib chutelab::data_synthetic Ceres::ceres
)
# The shipped rig case is the acceptance set-up: its three cameras and four plate heights.
target_compile_definitions(calib_tests PRIVATE
  CHUTELAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
