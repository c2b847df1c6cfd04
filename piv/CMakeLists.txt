chutelab_add_library(piv
  SOURCES
    src/correlation.cpp
    src/deform.cpp
    src/mask.cpp
    src/multipass.cpp
    src/options.cpp
    src/piv_grid.cpp
    src/status.cpp
    src/validation.cpp
  PUBLIC_DEPS
    chutelab::core
  PRIVATE_DEPS
    PkgConfig::FFTW3F
    opencv_core opencv_imgproc
)
