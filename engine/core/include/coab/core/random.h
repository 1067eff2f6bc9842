// The engine's one random number generator: xoshiro256** (D. Blackman and S. Vigna, "Scrambled
// linear pseudorandom number generators", ACM TOMS 2021), seeded through SplitMix64.
//
// Every random choice of the engine comes from an Rng seeded by the user's seed (DESIGN.md
// section 5: one seeded generator per model), and every conversion to a real number or an index
// is done here, in integer arithmetic or with one exactly rounded operation, so the same seed gives
// the same sequence on every platform and compiler (std::uniform_*_distribution are not specified
// bit for bit across standard libraries, so the engine does not use them).
#pragma once

#include <cstdint>

namespace coab {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) { reseed(seed); }

  void reseed(std::uint64_t seed) {
    std::uint64_t x = seed;
    for (std::uint64_t& word : s_)
      word = splitMix64(x);
  }

  // The next 64 random bits.
  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform in [0, 1): the top 53 bits times 2^-53 (exact).
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

  // Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }

  // Uniform integer in [0, n) for n >= 1 (bitmask rejection: draws masked to the next power of
  // two until one is below n; unbiased, and fewer than two draws on average).
  std::uint64_t below(std::uint64_t n) {
    if (n <= 1) return 0;
    std::uint64_t mask = n - 1;
    mask |= mask >> 1;
    mask |= mask >> 2;
    mask |= mask >> 4;
    mask |= mask >> 8;
    mask |= mask >> 16;
    mask |= mask >> 32;
    for (;;) {
      const std::uint64_t x = next() & mask;
      if (x < n) return x;
    }
  }

  // An independent generator for sub-task `stream` (a thread's share of a batch, a face of a
  // primitive): seeded from this generator's current state and the stream number, without
  // advancing this one. Deterministic for (state, stream).
  Rng split(std::uint64_t stream) const {
    Rng r(0);
    std::uint64_t x = s_[0] ^ (s_[3] + 0x9e3779b97f4a7c15ull * (stream + 1));
    for (std::uint64_t& word : r.s_)
      word = splitMix64(x);
    return r;
  }

  static std::uint64_t splitMix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
};

}  // namespace coab
