add_executable(chutelab
  main.cpp
  info.cpp
  piv.cpp
  dem.cpp
  synth.cpp
  calib.cpp
  ptv.cpp
  validate.cpp
  demo.cpp
)
target_link_libraries(chutelab PRIVATE chutelab::core chutelab::piv chutelab::dem chutelab::data_synthetic chutelab::calib chutelab::ptv chutelab::validate chutelab::demo CLI11::CLI11)
chutelab_target_settings(chutelab)
# The program lands at build/chutelab, the path the README names.
set_target_properties(chutelab PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
