// numpy-compatible random numbers, bit for bit.
//
// Reproduces numpy's SeedSequence -> PCG64 -> Generator chain for exactly the
// methods highway-env uses (random, uniform, choice/integers), including the
// buffered 32-bit half that PCG64 keeps between calls. See
// spec/numpy-random.md. Build with -ffp-contract=off: uniform() must round
// the multiply and the add separately.
#pragma once

#include <array>
#include <cstdint>

namespace sarad::sim {

// numpy.random.SeedSequence(seed) with no spawn key, for seeds < 2^64.
class SeedSequence {
 public:
  explicit SeedSequence(uint64_t seed);

  // generate_state(n, uint32) for n = N.
  template <int N>
  std::array<uint32_t, N> generate_state_u32() const {
    std::array<uint32_t, N> out{};
    uint32_t h = kInitB;
    for (int i = 0; i < N; ++i) {
      uint32_t v = pool_[i % 4];
      v ^= h;
      h *= kMultB;
      v *= h;
      v ^= v >> 16;
      out[i] = v;
    }
    return out;
  }
  // generate_state(4, uint64): even word is the low half.
  std::array<uint64_t, 4> generate_state_u64x4() const;
  const std::array<uint32_t, 4>& pool() const { return pool_; }

 private:
  static constexpr uint32_t kInitB = 0x8b51f9dd;
  static constexpr uint32_t kMultB = 0x58f38ded;
  std::array<uint32_t, 4> pool_{};
};

// The complete PCG64 state as numpy holds it (128-bit LCG + buffered half).
struct Pcg64State {
  unsigned __int128 state = 0;
  unsigned __int128 inc = 0;
  bool has_uint32 = false;
  uint32_t uinteger = 0;
};

// numpy.random.Generator(PCG64(SeedSequence(seed))), the subset highway-env uses.
// Copyable: a copy continues the same stream.
class NumpyGenerator {
 public:
  explicit NumpyGenerator(uint64_t seed);
  // Reseed from a SeedSequence built out of 128 bits of OS entropy
  // (what numpy does for SeedSequence(None)).
  static NumpyGenerator from_entropy();

  uint64_t next_uint64();
  uint32_t next_uint32();  // buffered: low half first, high half next call
  double random();         // [0, 1) with 53 random bits
  // lo + (hi - lo) * random(), range rounded to double first, as numpy does.
  double uniform(double low, double high);
  // choice(n) == integers(0, n): unmasked Lemire on the buffered 32-bit
  // halves for n <= 2^32. REQUIRES: n >= 1.
  int64_t choice(int64_t n);
  // standard_normal() (and normal() = normal(0, 1)): numpy's 256-layer
  // ziggurat on whole 64-bit outputs (docs/spec/road-network.md s.16); never
  // touches the buffered 32-bit half.
  double standard_normal();

  const Pcg64State& state() const { return state_; }
  void set_state(const Pcg64State& s) { state_ = s; }

 private:
  NumpyGenerator() = default;
  void seed_from(const SeedSequence& seq);
  void step();
  Pcg64State state_;
};

}  // namespace sarad::sim
