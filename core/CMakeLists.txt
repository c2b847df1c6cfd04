# The git hash is fixed at configure time; re-run cmake to refresh it.
execute_process(COMMAND git rev-parse --short=10 HEAD WORKING_DIRECTORY ${PROJECT_SOURCE_DIR}
                OUTPUT_VARIABLE CHUTELAB_GIT_HASH OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
if(NOT CHUTELAB_GIT_HASH)
  set(CHUTELAB_GIT_HASH "unknown")
endif()
configure_file(src/version.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/version.cpp @ONLY)

chutelab_add_library(core
  SOURCES
    src/atomic_file.cpp
    src/bmp_codec.cpp
    src/calibration_manifest.cpp
    src/camera.cpp
    src/camera_io.cpp
    src/camera_model.cpp
    src/case_file.cpp
    src/command.cpp
    src/csv.cpp
    src/describe.cpp
    src/error.cpp
    src/field_error.cpp
    src/outputs.cpp
    src/polynomial_camera.cpp
    src/grid.cpp
    src/hdf5.cpp
    src/image.cpp
    src/image_io.cpp
    src/jpeg_codec.cpp
    src/png_codec.cpp
    src/progress.cpp
    src/run_context.cpp
    src/tiff_codec.cpp
    src/triangulation.cpp
    ${CMAKE_CURRENT_BINARY_DIR}/version.cpp
  PUBLIC_DEPS
    Eigen3::Eigen
    tomlplusplus::tomlplusplus
    OpenMP::OpenMP_CXX
  PRIVATE_DEPS
    opencv_core opencv_imgproc TIFF::TIFF PNG::PNG JPEG::JPEG
    hdf5::hdf5 ZLIB::ZLIB PkgConfig::LIBDEFLATE
)
