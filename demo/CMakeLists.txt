# chutelab demo: the pipeline end to end, over every library (demo.hpp).
chutelab_add_library(demo
  SOURCES
    src/demo.cpp
  PUBLIC_DEPS
    chutelab::core
    chutelab::validate
  PRIVATE_DEPS
    chutelab::dem
    chutelab::data_synthetic
    chutelab::calib
    chutelab::piv
    chutelab::ptv
)
