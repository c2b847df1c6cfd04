
# The report's figure script, shipped inside the program: validate writes it into each report.
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/scripts/report.py CHUTELAB_REPORT_SCRIPT)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS scripts/report.py)
configure_file(scripts/report_script.hpp.in ${CMAKE_CURRENT_BINARY_DIR}/generated/report_script.hpp
               @ONLY)

chutelab_add_library(validate
  SOURCES
    src/compare.cpp
    src/compare_inputs.cpp
    src/frictionless_particle.cpp
    src/inputs.cpp
    src/report.cpp
  PUBLIC_DEPS
    chutelab::core
  PRIVATE_DEPS
    chutelab::dem
    nlohmann_json::nlohmann_json
)
target_include_directories(chutelab_validate PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
