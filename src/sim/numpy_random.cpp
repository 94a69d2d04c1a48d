#include "sim/numpy_random.h"

#include <array>
#include <cmath>
#include <random>
#include <stdexcept>

namespace sarad::sim {
namespace {

constexpr uint32_t kInitA = 0x43b0d7e5;
constexpr uint32_t kMultA = 0x931e8875;
constexpr uint32_t kMixMultL = 0xca01f9dd;
constexpr uint32_t kMixMultR = 0x4973f715;

constexpr unsigned __int128 kPcgMult =
    (static_cast<unsigned __int128>(0x2360ed051fc65da4ULL) << 64) | 0x4385df649fccf645ULL;

uint32_t mix(uint32_t x, uint32_t y) {
  uint32_t r = kMixMultL * x - kMixMultR * y;
  return r ^ (r >> 16);
}

// hashmix with the running multiplier h shared by one mixing pass.
uint32_t hashmix(uint32_t v, uint32_t* h) {
  v ^= *h;
  *h *= kMultA;
  v *= *h;
  v ^= v >> 16;
  return v;
}

uint64_t rotr64(uint64_t x, unsigned r) { return (x >> r) | (x << ((64 - r) & 63)); }

// numpy's normal ziggurat: 256 layers; layer i > 0 spans |x| < x_i = w[i] 2^52
// (x_255 = r, the tail's start), layer 0 is the base strip with the tail.
// The widths are numpy's own (ziggurat_widths.inc, measured from numpy by
// tools/ziggurat_tables.py); the magnitude bounds k and the heights
// f(x_i) = exp(-x_i^2 / 2) follow from them as numpy's tables do, bit for bit.
struct Ziggurat {
  static constexpr double kR = 3.6541528853610087963519472518;     // x_255
  static constexpr double kInvR = 0.27366123732975827203338247596;  // 1 / kR
  std::array<double, 256> w;
  std::array<uint64_t, 256> k;  // fast path iff the 52-bit magnitude < k[idx]
  std::array<double, 256> f;
  Ziggurat() : w{
#include "sim/ziggurat_widths.inc"
  } {
    constexpr double kScale = 4503599627370496.0;  // 2^52
    const double q = w[0] * kScale;  // the base strip's area over f(r)
    k[0] = static_cast<uint64_t>((kR / q) * kScale);
    k[1] = 0;
    for (int i = 1; i < 255; ++i) k[i + 1] = static_cast<uint64_t>((w[i] * kScale) / (w[i + 1] * kScale) * kScale);
    f[0] = 1;
    for (int i = 1; i < 256; ++i) {
      const double x = w[i] * kScale;
      f[i] = std::exp(-0.5 * x * x);
    }
  }
};

}  // namespace

double NumpyGenerator::standard_normal() {
  static const Ziggurat z;
  for (;;) {
    const uint64_t bits = next_uint64();
    const int idx = static_cast<int>(bits & 0xff);
    const uint64_t rest = bits >> 8;
    const uint64_t rabs = (rest >> 1) & 0x000fffffffffffffULL;
    double x = static_cast<double>(rabs) * z.w[idx];
    if (rest & 1) x = -x;
    if (rabs < z.k[idx]) return x;
    if (idx == 0) {  // the tail beyond r
      for (;;) {
        const double xx = -Ziggurat::kInvR * std::log1p(-random());
        const double yy = -std::log1p(-random());
        if (yy + yy > xx * xx) return ((rabs >> 8) & 1) ? -(Ziggurat::kR + xx) : Ziggurat::kR + xx;
      }
    }
    if ((z.f[idx - 1] - z.f[idx]) * random() + z.f[idx] < std::exp(-0.5 * x * x)) return x;
  }
}

SeedSequence::SeedSequence(uint64_t seed) {
  // entropy words, least significant first; no zero padding
  uint32_t words[2] = {static_cast<uint32_t>(seed), static_cast<uint32_t>(seed >> 32)};
  const int length = (seed >> 32) ? 2 : 1;
  uint32_t h = kInitA;
  for (int i = 0; i < 4; ++i) pool_[i] = hashmix(i < length ? words[i] : 0, &h);
  for (int src = 0; src < 4; ++src) {
    for (int dst = 0; dst < 4; ++dst) {
      if (dst != src) pool_[dst] = mix(pool_[dst], hashmix(pool_[src], &h));
    }
  }
}

std::array<uint64_t, 4> SeedSequence::generate_state_u64x4() const {
  const auto w = generate_state_u32<8>();
  std::array<uint64_t, 4> out{};
  for (int j = 0; j < 4; ++j) out[j] = w[2 * j] | (static_cast<uint64_t>(w[2 * j + 1]) << 32);
  return out;
}

NumpyGenerator::NumpyGenerator(uint64_t seed) { seed_from(SeedSequence(seed)); }

NumpyGenerator NumpyGenerator::from_entropy() {
  // SeedSequence(None) draws 128 bits; we fold them into one 64-bit seed,
  // which is as unpredictable and needs no bignum entropy words.
  std::random_device device;
  const uint64_t seed = (static_cast<uint64_t>(device()) << 32) | device();
  NumpyGenerator g;
  g.seed_from(SeedSequence(seed));
  return g;
}

void NumpyGenerator::seed_from(const SeedSequence& seq) {
  const auto w = seq.generate_state_u64x4();
  const unsigned __int128 initstate = (static_cast<unsigned __int128>(w[0]) << 64) | w[1];
  const unsigned __int128 initseq = (static_cast<unsigned __int128>(w[2]) << 64) | w[3];
  state_ = Pcg64State{};
  state_.inc = (initseq << 1) | 1;
  step();
  state_.state += initstate;
  step();
}

void NumpyGenerator::step() { state_.state = state_.state * kPcgMult + state_.inc; }

uint64_t NumpyGenerator::next_uint64() {
  step();
  const uint64_t hi = static_cast<uint64_t>(state_.state >> 64);
  const uint64_t lo = static_cast<uint64_t>(state_.state);
  return rotr64(hi ^ lo, static_cast<unsigned>(state_.state >> 122));
}

uint32_t NumpyGenerator::next_uint32() {
  if (state_.has_uint32) {
    state_.has_uint32 = false;
    return state_.uinteger;
  }
  const uint64_t x = next_uint64();
  state_.has_uint32 = true;
  state_.uinteger = static_cast<uint32_t>(x >> 32);
  return static_cast<uint32_t>(x);
}

double NumpyGenerator::random() {
  return static_cast<double>(next_uint64() >> 11) * (1.0 / 9007199254740992.0);
}

double NumpyGenerator::uniform(double low, double high) {
  const double range = high - low;
  if (!(range >= 0)) throw std::invalid_argument("uniform: high - low < 0");
  const double scaled = range * random();
  return low + scaled;
}

int64_t NumpyGenerator::choice(int64_t n) {
  if (n < 1) throw std::invalid_argument("choice: a must be >= 1");
  const uint64_t rng = static_cast<uint64_t>(n - 1);
  if (rng == 0) return 0;
  if (rng <= 0xffffffffULL) {
    const uint64_t count = rng + 1;
    uint64_t m = static_cast<uint64_t>(next_uint32()) * count;
    uint32_t low = static_cast<uint32_t>(m);
    if (low < count) {
      const uint32_t threshold = static_cast<uint32_t>((0xffffffffULL - rng) % count);
      while (low < threshold) {
        m = static_cast<uint64_t>(next_uint32()) * count;
        low = static_cast<uint32_t>(m);
      }
    }
    return static_cast<int64_t>(m >> 32);
  }
  // 64-bit Lemire on full outputs
  const uint64_t count = rng + 1;
  unsigned __int128 m = static_cast<unsigned __int128>(next_uint64()) * count;
  uint64_t low = static_cast<uint64_t>(m);
  if (low < count) {
    const uint64_t threshold = (0xffffffffffffffffULL - rng) % count;
    while (low < threshold) {
      m = static_cast<unsigned __int128>(next_uint64()) * count;
      low = static_cast<uint64_t>(m);
    }
  }
  return static_cast<int64_t>(m >> 64);
}

}  // namespace sarad::sim
