// Seeded random streams: every draw in a simulator comes from an Rng seeded
// from (seed, stream), so runs are reproducible bitwise whatever the thread
// count, and each consumer (wind, each sensor) has its own independent stream.
// Hot loops draw from a FastRng seeded from such an Rng.
#pragma once

#include <bit>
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
  kAhrs = 8,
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

// Generator for per-step draws: xoshiro256++ (Blackman & Vigna 2018, period
// 2^256 - 1) read through a 256-layer ziggurat normal sampler (Marsaglia &
// Tsang 2000), seeded from an Rng. Rng::Normal() (mt19937_64 +
// std::normal_distribution) costs ~30 ns a draw; a Normal() here costs a few
// ns, with 32 bytes of state instead of 2.5 kB. Same seed, same sequence.
class FastRng {
 public:
  FastRng();  // fixed state, not seeded from anything: Seed before drawing
  FastRng(std::uint64_t seed, RngStream stream) : FastRng() { Seed(seed, stream); }

  // Four state words from `root` (advances it, so several FastRng can share one root).
  void Seed(Rng& root);
  // Seeds from Rng(seed, stream).
  void Seed(std::uint64_t seed, RngStream stream) {
    Rng root(seed, stream);
    Seed(root);
  }

  // 64 random bits.
  std::uint64_t Next() {
    const std::uint64_t result = Rotl(s_[0] + s_[3], 23) + s_[0];
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = Rotl(s_[3], 45);
    return result;
  }
  // Uniform draw in [0, 1), 53 random bits.
  double Uniform() { return static_cast<double>(Next() >> 11) * 0x1.0p-53; }
  // Standard normal draw N(0, 1). Inline fast path: one engine output and one
  // comparison for ~99% of draws.
  double Normal() {
    // One draw gives the layer (low 8 bits), the sign (bit 8) and the abscissa (top 53 bits).
    const std::uint64_t bits = Next();
    const int i = static_cast<int>(bits & 0xFF);
    const double x = static_cast<double>(bits >> 11) * 0x1.0p-53 * zig_x_[i];
    if (x < zig_x_[i + 1]) [[likely]] return WithSign(x, bits);  // inside the layer's core rectangle
    return NormalSlow(bits);
  }

 private:
  static std::uint64_t Rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  // Applies the sign carried by bit 8 of `bits` without a branch (the sign is a coin flip).
  static double WithSign(double x, std::uint64_t bits) {
    return std::bit_cast<double>(std::bit_cast<std::uint64_t>(x) ^ ((bits & 0x100) << 55));
  }
  double NormalSlow(std::uint64_t bits);  // wedges and tail of the ziggurat (~1% of draws)

  std::uint64_t s_[4] = {1, 2, 3, 4};
  // Shared static ziggurat tables (257 layer edges, 257 densities), fetched at
  // construction: no static-init guard on the hot path.
  const double* zig_x_ = nullptr;
  const double* zig_f_ = nullptr;
};

}  // namespace tiltsitter
