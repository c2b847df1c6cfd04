#pragma once
// How the force pass and the integrator share particles between threads. The cell-sorted
// particles are cut into a number of chunks fixed by the particle count alone (so results do
// not depend on the number of threads); thread t takes the contiguous chunks
// [first[t], first[t + 1]), and keeps them step after step, with their cache lines. The split
// follows the threads' measured times: on a VM two vCPUs often run a third apart.

#include <cstddef>
#include <vector>

namespace chutelab::dem {

// Below this many particles a parallel region costs more than it saves (fork and join take
// microseconds); results do not depend on it, since no loop reduces floating point.
inline constexpr std::size_t kParallelMin = 512;

// The force chunks of n particles: enough for the threads to share the work evenly when one
// runs slower. Pairs across chunks cost a little more (they go through a list).
std::size_t force_chunks(std::size_t n);

struct WorkSplit {
  std::vector<std::size_t> first;   // thread t: force chunks [first[t], first[t + 1])
  std::vector<double> seconds;      // its force pass, smoothed over steps
  std::vector<double> last;         // its last force pass
  std::vector<std::size_t> bounds;  // thread_bounds()

  // For n particles and the threads OpenMP offers; keeps the split if those did not change.
  void reset(std::size_t n);
  std::size_t threads() const { return first.size() - 1; }
  std::size_t chunks() const { return first.back(); }
  // Chunk c's particles: [chunk_begin(n, c), chunk_begin(n, c + 1)).
  std::size_t chunk_begin(std::size_t n, std::size_t c) const { return n * c / chunks(); }
  // Each thread's first particle, and n (no allocation per step).
  const std::vector<std::size_t>& thread_bounds(std::size_t n);
  // After a force pass, from the times in `last`: a thread slower than its neighbour by more
  // than one and a half of its chunks gives that neighbour a chunk.
  void balance();
};

}  // namespace chutelab::dem
