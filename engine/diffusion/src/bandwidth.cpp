// STREAM-like triad (a = b + s c over doubles) on the diffusion solver's worker pool, the
// bandwidth reference of `coabstract bench diffusion` (see coab/diffusion/bandwidth.h). Counts 24
// bytes per element (two reads, one write), as STREAM does; write-allocate traffic is not
// counted, so on machines that read a line before writing it the true traffic is 4/3 of that.
#include <algorithm>
#include <chrono>
#include <memory>
#include <new>
#include <thread>

#include "coab/diffusion/bandwidth.h"
#include "thread_pool.h"

namespace coab::diffusion {

Result<TriadResult> measureTriad(std::size_t elements, int repeats, int threads) {
  if (elements < 1024 || repeats < 1) {
    return makeError(ErrorCode::kInvalidArgument,
                     "triad: needs at least 1024 elements and 1 repeat");
  }
  try {
    if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
    detail::ThreadPool pool(threads);
    const int tasks = pool.size();
    // Uninitialized storage, first touched by the thread that later streams it.
    std::unique_ptr<double[]> a(new double[elements]);
    std::unique_ptr<double[]> b(new double[elements]);
    std::unique_ptr<double[]> c(new double[elements]);
    auto block = [&](int t, std::size_t& lo, std::size_t& hi) {
      lo = elements * static_cast<std::size_t>(t) / static_cast<std::size_t>(tasks);
      hi = elements * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(tasks);
    };
    pool.run(tasks, [&](int t) {
      std::size_t lo, hi;
      block(t, lo, hi);
      for (std::size_t i = lo; i < hi; ++i) {
        a[i] = 0.0;
        b[i] = 1.0;
        c[i] = 2.0;
      }
    });
    const double s = 3.0;
    double best = 1e300;
    for (int k = 0; k < repeats; ++k) {
      const auto t0 = std::chrono::steady_clock::now();
      pool.run(tasks, [&](int t) {
        std::size_t lo, hi;
        block(t, lo, hi);
        double* __restrict pa = a.get();
        const double* __restrict pb = b.get();
        const double* __restrict pc = c.get();
        for (std::size_t i = lo; i < hi; ++i)
          pa[i] = pb[i] + s * pc[i];
      });
      const double ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      best = std::min(best, ms);
    }
    TriadResult out;
    out.best_ms = best;
    out.elements = elements;
    out.threads = tasks;
    out.gbps = 24.0 * static_cast<double>(elements) / (best * 1e-3) / 1e9;
    return out;
  } catch (const std::bad_alloc&) {
    return makeError(ErrorCode::kLimitExceeded, "triad: out of host memory");
  }
}

}  // namespace coab::diffusion
