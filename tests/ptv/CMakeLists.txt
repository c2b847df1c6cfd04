chutelab_add_test(ptv_tests
  SOURCES
    acceptance_test.cpp
    blobs_test.cpp
    correspond_test.cpp
    detect_test.cpp
    fields_test.cpp
    smooth_test.cpp
    tracks_file_test.cpp
    track_test.cpp
    visibility_test.cpp
  DEPS chutelab::ptv chutelab::data_synthetic chutelab::calib chutelab::dem opencv_core
    opencv_imgproc
)
target_compile_definitions(ptv_tests PRIVATE
  CHUTELAB_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples")
