// numpy's SeedSequence / PCG64 / Generator, against spec/numpy-random.md s.6.
#include "sim/numpy_random.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace sarad::sim {
namespace {

TEST(SeedSequenceTest, PoolAndStateMatchNumpy) {
  const SeedSequence s0(0);
  EXPECT_EQ(s0.pool(), (std::array<uint32_t, 4>{0xfe40eb07, 0x4f363a36, 0x4eb2009d, 0xc89a7aa7}));
  EXPECT_EQ(s0.generate_state_u32<4>(), (std::array<uint32_t, 4>{0xb0f478be, 0xdb2cd7e7, 0x2c71ba49, 0xabf4641a}));
  EXPECT_EQ(SeedSequence(12345).generate_state_u64x4(),
            (std::array<uint64_t, 4>{0xb5ae6482a03d837cULL, 0xbbe2996ffa1f7a2fULL, 0x64e39a9f37158f94ULL,
                                     0x3ebb0f96a013fd73ULL}));
  EXPECT_EQ(SeedSequence(42).pool(), (std::array<uint32_t, 4>{0x631d3606, 0x07ae90ae, 0x6fc4be28, 0x2ced5c75}));
}

TEST(Pcg64Test, SeededStateMatchesNumpy) {
  const NumpyGenerator g(1);
  const auto hex128 = [](unsigned __int128 v) {
    char buf[40];
    std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(v >> 64),
                  static_cast<unsigned long long>(v));
    return std::string(buf);
  };
  EXPECT_EQ(hex128(g.state().state), "9c5b484bfedb756c2a6e7d6f320fbc7e");
  EXPECT_EQ(hex128(g.state().inc), "922af2da2645f895a19857b95740937b");
  EXPECT_FALSE(g.state().has_uint32);
}

TEST(Pcg64Test, SequenceIsPinned) {
  NumpyGenerator g(42);
  EXPECT_EQ(g.next_uint64(), 0xc621fbcd16d92688ULL);
  EXPECT_EQ(g.next_uint64(), 0x705a5661a791ffc1ULL);
  EXPECT_EQ(g.next_uint64(), 0xdbcd12c26eda1624ULL);
  EXPECT_EQ(g.next_uint64(), 0xb286b60e1600888dULL);
}

TEST(GeneratorTest, RandomMatchesNumpy) {
  NumpyGenerator g(0);
  EXPECT_DOUBLE_EQ(g.random(), 0.63696168732145431);
  EXPECT_EQ(g.random(), 0.26978671376387031);
  EXPECT_EQ(g.random(), 0.040973523936194689);
  EXPECT_EQ(g.random(), 0.016527635528529094);
}

TEST(GeneratorTest, ChoiceUsesBufferedHalves) {
  const int expected[4][6] = {{3, 2, 2, 1, 1, 0}, {1, 2, 3, 3, 0, 0}, {0, 3, 2, 1, 1, 3}, {2, 0, 3, 1, 0, 3}};
  const uint64_t seeds[4] = {0, 1, 42, 12345};
  for (int s = 0; s < 4; ++s) {
    NumpyGenerator g(seeds[s]);
    for (int k = 0; k < 6; ++k) EXPECT_EQ(g.choice(4), expected[s][k]) << "seed " << seeds[s] << " draw " << k;
  }
}

TEST(GeneratorTest, ChoiceOfOneDrawsNothing) {
  NumpyGenerator a(7), b(7);
  EXPECT_EQ(a.choice(1), 0);
  EXPECT_EQ(a.next_uint64(), b.next_uint64());
}

// The draw sequence of highway-v0's reset(seed=0), spec table s.6.
TEST(GeneratorTest, HighwayResetDrawsMatchNumpy) {
  NumpyGenerator g(0);
  EXPECT_EQ(g.choice(4), 3);
  EXPECT_EQ(g.uniform(0.9, 1.1), 0.95395734275277411);
  EXPECT_EQ(g.choice(4), 2);
  EXPECT_EQ(g.uniform(0.7 * 30, 0.8 * 30), 21.122920571808585);
  EXPECT_EQ(g.uniform(0.9, 1.1), 0.90330552710570589);
  EXPECT_EQ(g.uniform(3.5, 4.5), 4.3132702392002722);
  EXPECT_EQ(g.choice(4), 2);
  EXPECT_EQ(g.uniform(21, 24), 22.819907327301539);
  EXPECT_EQ(g.uniform(0.9, 1.1), 1.0458993121967997);
  EXPECT_EQ(g.uniform(3.5, 4.5), 4.043624991465423);
  EXPECT_EQ(g.choice(4), 3);
}

// Generator.normal() (numpy 1.24.2's values), the ziggurat's fast path and
// its other draws alike, and how it shares the stream with uniform.
TEST(GeneratorTest, NormalMatchesNumpy) {
  NumpyGenerator g(0);
  for (double want : {0.1257302210933933, -0.1321048632913019, 0.6404226504432821, 0.10490011715303971,
                      -0.535669373161111, 0.36159505490948474}) {
    EXPECT_EQ(g.normal(), want);
  }
  NumpyGenerator h(5);
  h.uniform(0, 1);
  EXPECT_EQ(h.normal(), -1.324358995628145);
  EXPECT_EQ(h.normal(), -0.24836162209524854);
  EXPECT_EQ(h.normal(), 0.4204452380655215);
  EXPECT_EQ(h.uniform(0, 1), 0.053930702381656426);
  NumpyGenerator tail(755);  // its first draw lies in the tail, beyond 3.654
  EXPECT_EQ(tail.normal(), -4.38237508460643);
  EXPECT_EQ(tail.normal(), 0.7729502847855024);
}

// normal() against numpy 1.24's default_rng(seed).standard_normal:
// the first draws to the bit, then 200,000 draws (about 60 of them in the
// tail beyond r, about 2,000 through a layer's second test) hashed by their
// bits (FNV-1a over 64-bit words), then the next raw output (the same
// number of outputs consumed).
TEST(GeneratorTest, NormalMatchesNumpyOver200000Draws) {
  struct Expected {
    uint64_t seed;
    double first[3];
    uint64_t hash, next;
  };
  const Expected cases[] = {
      {0, {0.1257302210933933, -0.1321048632913019, 0.6404226504432821}, 0x1ed1c4bc6d6caf9fULL, 0x29840d98b08f0296ULL},
      {1, {0.345584192064786, 0.8216181435011584, 0.33043707618338714}, 0x930c4c62cc8d5786ULL, 0x9a294c71270ebe8aULL},
      {42, {0.30471707975443135, -1.0399841062404955, 0.7504511958064572}, 0xeefe3e225e340ba3ULL, 0xb8482f9cbbcc20feULL},
  };
  for (const Expected& e : cases) {
    SCOPED_TRACE(e.seed);
    NumpyGenerator first(e.seed);
    for (double want : e.first) EXPECT_EQ(first.normal(), want);
    NumpyGenerator g(e.seed);
    uint64_t hash = 14695981039346656037ULL;
    int tail = 0;
    for (int k = 0; k < 200000; ++k) {
      const double x = g.normal();
      tail += std::fabs(x) > 3.6541528853610088;
      uint64_t bits;
      std::memcpy(&bits, &x, sizeof bits);
      hash = (hash ^ bits) * 1099511628211ULL;
    }
    EXPECT_GT(tail, 40);
    EXPECT_EQ(hash, e.hash);
    EXPECT_EQ(g.next_uint64(), e.next);
  }
}

// A normal draw leaves the buffered 32-bit half for the next bounded draw
// (highway-env's roundabout interleaves them).
TEST(GeneratorTest, NormalKeepsTheBufferedHalf) {
  NumpyGenerator a(5), b(5);
  a.choice(3);
  b.choice(3);
  a.normal();
  const uint32_t pending = b.state().uinteger;
  ASSERT_TRUE(a.state().has_uint32);
  EXPECT_EQ(a.state().uinteger, pending);
}

TEST(GeneratorTest, ChoiceIsUniformForThreeLanes) {
  NumpyGenerator g(3);
  int counts[3] = {0, 0, 0};
  for (int k = 0; k < 30000; ++k) ++counts[g.choice(3)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 400);
}

}  // namespace
}  // namespace sarad::sim
