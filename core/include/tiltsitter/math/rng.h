// Seeded random streams: every draw in a simulator comes from an Rng seeded
// from (seed, stream), so runs are reproducible bitwise whatever the thread
// count, and each consumer (wind, each sensor) has its own independent stream.
#pragma once

#include <cstdint>
#include <random>

namespace tiltsitter {

// Well-known stream ids; each consumer of randomness owns one.
enum class RngStream : std::uint64_t {
  kWind = 1,
  kGyro = 2,
  kAccel = 3,
  kPitot = 4,
  kGps = 5,
  kLidar = 6,
  kReset = 7,
};

class Rng {
 public:
  Rng() : Rng(0, 0) {}
  Rng(std::uint64_t seed, std::uint64_t stream) { Seed(seed, stream); }
  Rng(std::uint64_t seed, RngStream stream) : Rng(seed, static_cast<std::uint64_t>(stream)) {}

  // Reseeds the generator from (seed, stream) through std::seed_seq.
  void Seed(std::uint64_t seed, std::uint64_t stream) {
    std::seed_seq seq{static_cast<std::uint32_t>(seed), static_cast<std::uint32_t>(seed >> 32),
                      static_cast<std::uint32_t>(stream), static_cast<std::uint32_t>(stream >> 32),
                      0x7e1757u};
    engine_.seed(seq);
    normal_.reset();
  }
  // Standard normal draw N(0, 1).
  double Normal() { return normal_(engine_); }
  // Uniform draw in [lo, hi).
  double Uniform(double lo = 0.0, double hi = 1.0) {
    return std::uniform_real_distribution<double>(lo, hi)(engine_);
  }
  std::mt19937_64& engine() { return engine_; }

 private:
  std::mt19937_64 engine_;
  std::normal_distribution<double> normal_{0.0, 1.0};
};

}  // namespace tiltsitter
