#pragma once
// Deterministic randomness for the simulator. Every stage draws from its own
// std::mt19937_64 seeded from (seed, stream, index), so results do not depend
// on thread scheduling. Descriptors (millions of 128-d vectors that are
// regenerated on demand instead of stored) use a counter-based SplitMix64
// stream keyed by what they describe.
#include <cmath>
#include <cstdint>
#include <random>

namespace deepaat::sim {

inline uint64_t SplitMix64(uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

inline uint64_t HashKey(uint64_t a, uint64_t b) { return SplitMix64(a ^ SplitMix64(b)); }
inline uint64_t HashKey(uint64_t a, uint64_t b, uint64_t c) { return HashKey(HashKey(a, b), c); }

// Stage ids for MakeRng, so that stages never share a stream.
enum class RngStream : uint64_t {
  kTerrain = 1,
  kPoints,
  kFlight,
  kCamera,
  kGps,
  kDetection,
  kMatching,
  kShuffle,
  kDescriptorPrototype,
  kDescriptorNoise,
  kClutterPrototype,
  kRender,
  kGpsOutliers,
  kRandomization,
  kHeadingMode,
};

inline std::mt19937_64 MakeRng(uint64_t seed, RngStream stream, uint64_t index = 0) {
  return std::mt19937_64(HashKey(seed, static_cast<uint64_t>(stream), index));
}

inline double Uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}
inline double Normal(std::mt19937_64& rng, double stddev) {
  return stddev > 0 ? std::normal_distribution<double>(0.0, stddev)(rng) : 0.0;
}
inline bool Bernoulli(std::mt19937_64& rng, double p) { return Uniform(rng, 0.0, 1.0) < p; }
// Rounds x up or down at random so that the expectation is x.
inline int StochasticRound(std::mt19937_64& rng, double x) {
  const double lower = std::floor(x);
  return static_cast<int>(lower) + (Uniform(rng, 0.0, 1.0) < x - lower ? 1 : 0);
}

// Counter-based stream: cheap to create per descriptor.
class CounterRng {
 public:
  explicit CounterRng(uint64_t key) : key_(key) {}
  uint64_t Next() { return SplitMix64(key_ + 0x632be59bd9b4e019ULL * ++counter_); }
  // Uniform in (0, 1).
  double Uniform01() {
    return (static_cast<double>(Next() >> 11) + 0.5) * (1.0 / 9007199254740992.0);
  }
  // Approximately standard normal (Irwin-Hall with 4 uniforms, rescaled).
  double ApproxNormal() {
    const uint64_t bits = Next();
    double sum = 0.0;
    for (int k = 0; k < 4; ++k) sum += static_cast<double>((bits >> (16 * k)) & 0xffff);
    return (sum / 65535.0 - 2.0) * 1.7320508075688772;  // var of sum of 4 U(0,1) = 1/3
  }

 private:
  uint64_t key_;
  uint64_t counter_ = 0;
};

}  // namespace deepaat::sim
