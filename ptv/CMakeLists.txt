chutelab_add_library(ptv
  SOURCES
    src/blobs.cpp
    src/correspond.cpp
    src/detect.cpp
    src/fields.cpp
    src/options.cpp
    src/pipeline.cpp
    src/preprocess.cpp
    src/run.cpp
    src/score.cpp
    src/smooth.cpp
    src/track.cpp
    src/tracks_file.cpp
    src/visibility.cpp
  PUBLIC_DEPS
    chutelab::core
  PRIVATE_DEPS
    chutelab::calib
    opencv_core opencv_imgproc
)
# At -O2 (the sanitizer build) GCC 12 reports -Wuninitialized inside its AVX-512 headers for
# Eigen's dynamic-size QR (the track smoothing), the false positive of calib/ (GCC bug 105593).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(chutelab_ptv PRIVATE -Wno-uninitialized)
endif()
