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
    Ceres::ceres opencv_core opencv_imgproc opencv_imgcodecs
)
# GCC 12 reports -Wmaybe-uninitialized inside its own AVX-512 headers when Eigen's dynamic-size
# QR and products are inlined with -march=native (GCC bug 105593, fixed in 13); the fits here are
# the only code of ours that uses those, so the warning is off for this target and compiler only.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(chutelab_calib PRIVATE -Wno-maybe-uninitialized)
endif()
