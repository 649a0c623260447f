#pragma once
// A seeded random generator whose streams are identical on every platform and compiler.
// std::uniform_real_distribution and friends are implementation-defined, so the library never
// uses them for anything that must reproduce: same seed, same dataset, same training run.
#include <cstdint>

namespace seegrasp {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 0) { reseed(seed); }

  // A generator for item `index` of a stream seeded with `seed`: the result depends on
  // (seed, index) only, so work can be split across threads or ranks without changing it.
  static Rng for_item(std::uint64_t seed, std::uint64_t index);

  void reseed(std::uint64_t seed);
  std::uint64_t next_u64();                      // xoshiro256**
  double uniform();                              // [0, 1), 53 random bits
  double uniform(double lo, double hi);          // [lo, hi)
  std::uint64_t below(std::uint64_t n);          // [0, n), unbiased; n > 0
  double normal();                               // standard normal (Box-Muller, no caching)

  // The full state, for checkpoints.
  struct State {
    std::uint64_t s[4];
  };
  State state() const { return State{{s_[0], s_[1], s_[2], s_[3]}}; }
  void set_state(const State& state);

 private:
  std::uint64_t s_[4];
};

// splitmix64: the mixing function that seeds Rng; also handy for hashing seeds together.
std::uint64_t splitmix64(std::uint64_t& state);

}  // namespace seegrasp
