chutelab_add_library(piv
  SOURCES
    src/correlation.cpp
    src/deform.cpp
    src/mask.cpp
    src/multipass.cpp
    src/options.cpp
    src/output.cpp
    src/piv_grid.cpp
    src/preprocess.cpp
    src/run.cpp
    src/sequence.cpp
    src/status.cpp
    src/uncertainty.cpp
    src/validation.cpp
  PUBLIC_DEPS
    chutelab::core
  PRIVATE_DEPS
    PkgConfig::FFTW3F
    opencv_core opencv_imgproc
)
# The correlation statistics copy 16-float rows; GCC turns such loops into memcpy calls, which
# cost more than the copies (measured with bench/piv_bench, docs/piv_uncertainty.md).
set_source_files_properties(src/uncertainty.cpp PROPERTIES COMPILE_OPTIONS
  "$<$<CXX_COMPILER_ID:GNU>:-fno-tree-loop-distribute-patterns>")
