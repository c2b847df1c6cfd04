# Helpers for the documentation, not part of the program: `stack_images` lays the views made by
# `chutelab synth` out as one labelled figure (docs/figures/make_synth_views.sh).
add_executable(stack_images stack_images.cpp)
target_link_libraries(stack_images PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
chutelab_target_settings(stack_images)

# `ptv_score TRUTH.h5 TRACKS.h5`: the PTV scorer of the tests and the benchmark, for a person.
add_executable(ptv_score ptv_score.cpp)
target_link_libraries(ptv_score PRIVATE chutelab::ptv)
chutelab_target_settings(ptv_score)
