# End-to-end tests of the program: they run build/chutelab and check exit codes and messages.
chutelab_add_test(app_tests SOURCES battery_test.cpp cli_test.cpp dem_cli_test.cpp piv_cli_test.cpp
                  synth_cli_test.cpp calib_cli_test.cpp ptv_cli_test.cpp
                  DEPS chutelab::core chutelab::dem)
target_compile_definitions(app_tests PRIVATE CHUTELAB_EXE="$<TARGET_FILE:chutelab>"
  CHUTELAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(app_tests chutelab)
