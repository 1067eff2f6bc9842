// Memory bandwidth reference for the diffusion benchmark: a STREAM-like triad a[i] = b[i] + s *
// c[i] over double arrays, run on the same worker threads as the CPU solver, so that a sweep's
// bandwidth can be read as a fraction of what the machine moves in the same run.
#pragma once

#include <cstddef>

#include "coab/core/result.h"

namespace coab::diffusion {

struct TriadResult {
  double gbps = 0.0;         // best-of-repeats 24 bytes per element / time, 1e9 bytes per second
  double best_ms = 0.0;      // fastest repeat
  std::size_t elements = 0;  // per array
  int threads = 0;
};

// Runs the triad `repeats` times over three arrays of `elements` doubles (the caller picks a size
// well above the last-level cache, e.g. 4 * 2^22) with `threads` workers (0 = hardware
// concurrency), each thread on a contiguous block it also initialized (first touch).
// Errors: kInvalidArgument (elements < 1024, repeats < 1), kLimitExceeded (out of memory).
Result<TriadResult> measureTriad(std::size_t elements, int repeats, int threads = 0);

}  // namespace coab::diffusion
