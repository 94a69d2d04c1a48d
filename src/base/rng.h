// Independent random streams derived from one run seed.
#pragma once

#include <cstdint>

namespace sarad {

// splitmix64 of (seed, stream): a well-mixed 64-bit seed for the named stream.
inline uint64_t stream_seed(uint64_t seed, uint64_t stream) {
  uint64_t z = seed + 0x9e3779b97f4a7c15ULL * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

// The streams of a training run.
enum Stream : uint64_t { kStreamExploration = 1, kStreamReplay = 2, kStreamTorch = 3, kStreamMemory = 4 };

}  // namespace sarad
