# Helpers for the documentation, not part of the program: `stack_images` lays the views made by
# `chutelab synth` out as one labelled figure (docs/figures/make_synth_views.sh).
add_executable(stack_images stack_images.cpp)
target_link_libraries(stack_images PRIVATE opencv_core opencv_imgproc opencv_imgcodecs)
chutelab_target_settings(stack_images)
