#include "tiltsitter/math/rng.h"

#include <cmath>

namespace tiltsitter {
namespace {

// Ziggurat tables for the standard normal (Marsaglia & Tsang 2000): 256 layers
// of equal area v under f(x) = exp(-x^2/2); layer 0 is the base strip plus the
// tail beyond r. r and v solved for 256 layers (high precision, offline).
constexpr int kZigLayers = 256;
constexpr double kZigR = 3.6541528853610087716;     // start of the tail
constexpr double kZigV = 0.0049286732339746553474;  // area of each layer

struct ZigguratTables {
  double x[kZigLayers + 1];  // layer edges, decreasing; x[0] = v / f(r) is the base strip width
  double f[kZigLayers + 1];  // exp(-x^2/2) at the edges
  ZigguratTables() {
    x[0] = kZigV / std::exp(-0.5 * kZigR * kZigR);
    x[1] = kZigR;
    for (int i = 1; i < kZigLayers - 1; ++i) {
      x[i + 1] = std::sqrt(-2.0 * std::log(std::exp(-0.5 * x[i] * x[i]) + kZigV / x[i]));
    }
    x[kZigLayers] = 0.0;
    for (int i = 0; i <= kZigLayers; ++i) f[i] = std::exp(-0.5 * x[i] * x[i]);
  }
};

// Function-local static: built on first use, safe even during static initialisation.
const ZigguratTables& Ziggurat() {
  static const ZigguratTables tables;
  return tables;
}

}  // namespace

FastRng::FastRng() : zig_x_(Ziggurat().x), zig_f_(Ziggurat().f) {}

void FastRng::Seed(Rng& root) {
  for (std::uint64_t& w : s_) w = root.engine()();
  if ((s_[0] | s_[1] | s_[2] | s_[3]) == 0) s_[0] = 1;  // the all-zero state is a fixed point
}

double FastRng::NormalSlow(std::uint64_t bits) {
  for (;;) {
    const int i = static_cast<int>(bits & 0xFF);
    const double x = static_cast<double>(bits >> 11) * 0x1.0p-53 * zig_x_[i];
    if (x < zig_x_[i + 1]) return WithSign(x, bits);
    if (i == 0) {
      // Tail beyond r (Marsaglia 1964): exponential proposal, rejection.
      double a, b;
      do {
        a = -std::log(1.0 - Uniform()) / kZigR;
        b = -std::log(1.0 - Uniform());
      } while (b + b < a * a);
      return WithSign(kZigR + a, bits);
    }
    // Wedge between the layer's rectangle and the curve.
    const double y = zig_f_[i] + Uniform() * (zig_f_[i + 1] - zig_f_[i]);
    if (y < std::exp(-0.5 * x * x)) return WithSign(x, bits);
    bits = Next();
  }
}

}  // namespace tiltsitter
