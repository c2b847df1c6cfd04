chutelab_add_test(core_tests
  SOURCES
    camera_test.cpp
    case_file_test.cpp
    command_test.cpp
    grid_test.cpp
    hdf5_test.cpp
    image_io_test.cpp
    outputs_test.cpp
    progress_test.cpp
    triangulation_test.cpp
  DEPS chutelab::core opencv_core opencv_imgcodecs TIFF::TIFF PNG::PNG JPEG::JPEG ZLIB::ZLIB
)
