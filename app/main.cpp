// chutelab: the table of sub-commands. Global flags (--threads, --quiet) may come before or
// after the sub-command; every failure leaves through run_command's exit codes.
#include <malloc.h>

#include <iostream>
#include <string>
#include <vector>

#include "chutelab/core/command.hpp"
#include "chutelab/core/error.hpp"
#include "chutelab/core/run_context.hpp"
#include "chutelab/core/version.hpp"
#include "commands.hpp"

namespace {

struct CommandEntry {
  const char* name;
  const char* summary;
  chutelab::app::Action (*add)(CLI::App&);
};

constexpr CommandEntry kCommands[] = {
    {"info", "Show what an HDF5 file or image sequence holds", chutelab::app::add_info_command},
    {"piv", "PIV of an image pair or sequence: multipass FFT correlation with deformation",
     chutelab::app::add_piv_command},
    {"dem", "Soft-sphere DEM in the co-rotating chute frame", chutelab::app::add_dem_command},
    {"synth", "Synthetic camera images with their truth", chutelab::app::add_synth_command},
    {"calib", "Camera calibration from plate images: polynomial or pinhole models",
     chutelab::app::add_calib_command},
    {"ptv", "3D particle tracking with three calibrated cameras, and its surface fields",
     chutelab::app::add_ptv_command},
    {"validate", "Measurements against the DEM and each other: a report with figures and metrics",
     chutelab::app::add_validate_command},
    {"demo", "The whole loop on an embedded case: DEM, images, calibration, PIV, PTV, report",
     chutelab::app::add_demo_command},
};

std::string quoted_command_line(int argc, char** argv) {
  std::string line;
  for (int k = 0; k < argc; ++k) {
    std::string arg = argv[k];
    if (arg.find_first_of(" \t'\"*?") != std::string::npos) arg = "'" + arg + "'";
    line += (k ? " " : "") + arg;
  }
  return line;
}

// "chutelab piv" or "chutelab synth ptv": the command the message is about.
std::string command_prefix(const CLI::App& app) {
  std::string prefix = "chutelab";
  for (const CLI::App* sub = &app;;) {
    const auto parsed = sub->get_subcommands();
    if (parsed.empty()) break;
    sub = parsed.front();
    prefix += " " + sub->get_name();
  }
  return prefix;
}

// CLI11's messages in our form: "what is wrong (which flag)". A value that does not convert is
// reported with the flag it was given to; the other messages already read as one line.
std::string parse_error_text(const CLI::ParseError& e) {
  const std::string what = e.what();
  const std::string head = "Could not convert: ";
  if (dynamic_cast<const CLI::ConversionError*>(&e) && what.rfind(head, 0) == 0) {
    const auto eq = what.find(" = ", head.size());
    if (eq != std::string::npos) {
      const std::string flag = what.substr(head.size(), eq - head.size());
      return "'" + what.substr(eq + 3) + "' is not a valid value (" + flag + ")";
    }
  }
  return what;
}

}  // namespace

int main(int argc, char** argv) {
  // Frames, planes and fields of a few hundred kB are allocated and freed for every pair or
  // frame. glibc serves blocks above 128 kB with mmap and returns them at free, so each one
  // costs fresh zeroed pages from the kernel. Kept in the heap, `chutelab piv --sequence` on
  // 100 pairs spent 0.2 s less in the kernel and 8 % less wall time (bench/piv_command.sh).
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 256 << 20);
  CLI::App app{"chutelab: measure and simulate granular flows down inclined, rotating chutes"};
  app.name("chutelab");
  app.set_version_flag("--version", chutelab::version_string());
  app.require_subcommand(0, 1);
  app.fallthrough();
  chutelab::RunContext context;
  app.add_option("--threads", context.threads,
                 "OpenMP threads, 1 to 4 x the cores (default: all cores)");
  app.add_flag("--quiet", context.quiet, "No progress reports on stderr");

  std::vector<std::pair<CLI::App*, chutelab::app::Action>> actions;
  for (const auto& entry : kCommands) {
    CLI::App* sub = app.add_subcommand(entry.name, entry.summary);
    actions.emplace_back(sub, entry.add(*sub));
  }

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::cerr << command_prefix(app) << ": error: " << parse_error_text(e) << "\n";
    return chutelab::kExitUserError;
  }
  context.command_line = quoted_command_line(argc, argv);
  const auto why =
      app.count("--threads") ? chutelab::thread_count_error(context.threads) : std::nullopt;
  if (why) {
    std::cerr << command_prefix(app) << ": error: " << *why << " (--threads)\n";
    return chutelab::kExitUserError;
  }
  chutelab::set_run_context(context);

  for (const auto& [sub, action] : actions) {
    if (sub->parsed()) {
      const std::string command = command_prefix(app).substr(std::string("chutelab ").size());
      return chutelab::run_command(command, action, std::cerr);
    }
  }
  std::cout << app.help();
  return chutelab::kExitUserError;
}
