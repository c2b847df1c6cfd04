#pragma once
// Process-wide settings that the program sets once from its command line: how many threads
// (--threads, nowhere else: DESIGN.md), whether to report progress (--quiet), and the command
// line itself, which every output file records.

#include <optional>
#include <string>

namespace chutelab {

struct RunContext {
  int threads = 0;  // 0 (no --threads): all cores
  bool quiet = false;
  std::string command_line;
};

// Thread counts from 1 to 4 × the cores are allowed (0: all cores); more only oversubscribe
// the machine, and OpenMP's runtime fails on absurd counts. The problem, or nothing.
std::optional<std::string> thread_count_error(long long threads);

// Sets the context and applies the thread count to OpenMP.
void set_run_context(RunContext context);
const RunContext& run_context();

// The number of OpenMP threads parallel regions will use.
int thread_count();

// The machine's physical memory, bytes (0 if unknown): the bound for up-front estimates.
double physical_memory_bytes();

// Current UTC time as ISO 8601 ("2026-12-13T02:46:23Z"), for file provenance.
std::string utc_timestamp();

}  // namespace chutelab
