chutelab_add_library(calib
  SOURCES
    src/calibration_file.cpp
    src/dots.cpp
    src/pinhole_fit.cpp
    src/plate_grid.cpp
    src/polynomial_fit.cpp
    src/residual_figure.cpp
    src/robust.cpp
    src/run.cpp
  PUBLIC_DEPS
    chutelab::core
  PRIVATE_DEPS
    Ceres::ceres opencv_core opencv_imgproc
)
# At -O2 (the sanitizer build) GCC 12 also reports -Wuninitialized inside its AVX-512 headers for
# Eigen's dynamic-size QR and SVD, the same false positive (GCC bug 105593); only the fits here
# use those.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(chutelab_calib PRIVATE -Wno-uninitialized)
endif()
