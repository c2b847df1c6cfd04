# The commit is stamped at build time, not configure time: files record the commit that wrote
# them (hdf5.hpp's common attributes), also after a pull without re-running cmake.
find_package(Git QUIET)
set(CHUTELAB_VERSION_CPP ${CMAKE_CURRENT_BINARY_DIR}/version.cpp)
set(CHUTELAB_WRITE_VERSION
    ${CMAKE_COMMAND} -DGIT_EXECUTABLE=${GIT_EXECUTABLE} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
    -DIN=${CMAKE_CURRENT_SOURCE_DIR}/src/version.cpp.in
    -DOUT=${CHUTELAB_VERSION_CPP} -DPROJECT_VERSION=${PROJECT_VERSION}
    -DCMAKE_BUILD_TYPE=${CMAKE_BUILD_TYPE} -P ${PROJECT_SOURCE_DIR}/cmake/WriteVersion.cmake)
execute_process(COMMAND ${CHUTELAB_WRITE_VERSION})  # so the source exists before the first build
add_custom_target(chutelab_version_stamp COMMAND ${CHUTELAB_WRITE_VERSION}
                  BYPRODUCTS ${CHUTELAB_VERSION_CPP} VERBATIM)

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
    ${CHUTELAB_VERSION_CPP}
  PUBLIC_DEPS
    Eigen3::Eigen
    tomlplusplus::tomlplusplus
    OpenMP::OpenMP_CXX
  PRIVATE_DEPS
    opencv_core opencv_imgproc TIFF::TIFF PNG::PNG JPEG::JPEG
    hdf5::hdf5 ZLIB::ZLIB PkgConfig::LIBDEFLATE
)
add_dependencies(chutelab_core chutelab_version_stamp)
