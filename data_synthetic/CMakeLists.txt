chutelab_add_library(data_synthetic
  SOURCES
    src/render.cpp
  PUBLIC_DEPS
    chutelab::core
    chutelab::dem
)
