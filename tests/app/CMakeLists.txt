# End-to-end tests of the program: they run build/chutelab and check exit codes and messages.
chutelab_add_test(app_tests SOURCES battery_test.cpp cli_test.cpp dem_cli_test.cpp piv_cli_test.cpp
                  synth_cli_test.cpp calib_cli_test.cpp ptv_cli_test.cpp validate_cli_test.cpp
                  DEPS chutelab::core chutelab::dem nlohmann_json::nlohmann_json)
target_compile_definitions(app_tests PRIVATE CHUTELAB_EXE="$<TARGET_FILE:chutelab>"
  CHUTELAB_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(app_tests chutelab)

# The whole loop, `chutelab demo --quick`, and its report in headless Chromium (issue #13). It
# takes about a minute in Release and four to five under the sanitizers, beside other tests.
chutelab_add_test(demo_tests SOURCES demo_test.cpp DEPS chutelab::core nlohmann_json::nlohmann_json
                  LABELS e2e TIMEOUT 1500)
target_compile_definitions(demo_tests PRIVATE CHUTELAB_EXE="$<TARGET_FILE:chutelab>")
add_dependencies(demo_tests chutelab)
