chutelab_add_library(dem
  SOURCES
    src/contact.cpp
    src/system.cpp
  PUBLIC_DEPS
    chutelab::core
)
