chutelab_add_library(ptv
  SOURCES
    src/correspond.cpp
    src/detect.cpp
    src/fields.cpp
    src/options.cpp
    src/pipeline.cpp
    src/preprocess.cpp
    src/run.cpp
    src/score.cpp
    src/track.cpp
    src/tracks_file.cpp
  PUBLIC_DEPS
    chutelab::core
  PRIVATE_DEPS
    chutelab::calib
    opencv_core opencv_imgproc
)
