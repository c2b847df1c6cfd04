#pragma once
// One file per sub-command (STYLE.md): each adds its flags to its CLI11 sub-app and returns the
// action that validates them and calls one library function.

#include <CLI/CLI.hpp>
#include <functional>

namespace chutelab::app {

using Action = std::function<void()>;

Action add_info_command(CLI::App& sub);
Action add_piv_command(CLI::App& sub);
Action add_dem_command(CLI::App& sub);
Action add_synth_command(CLI::App& sub);
Action add_calib_command(CLI::App& sub);
Action add_ptv_command(CLI::App& sub);
Action add_validate_command(CLI::App& sub);
Action add_demo_command(CLI::App& sub);

}  // namespace chutelab::app
