#pragma once
/// Deterministic random numbers that are the same on every platform and thread count.
///
/// Standard-library distributions are implementation-defined, so traytwin draws its own:
/// xoshiro256** seeded through SplitMix64, uniform doubles from the top 53 bits and normals by
/// Box-Muller. Every random choice in a scene derives from the scene seed through
/// `DeriveSeed(seed, stream, index)`, so adding a part or a pixel never shifts the draws of
/// another stream. `HashUniform` is counter-based (no state): the value for a pixel depends only
/// on the seed and the pixel, which keeps parallel noise generation deterministic.

#include <cstdint>

namespace traytwin {

/// One SplitMix64 step: a strong 64-bit mixing function.
uint64_t SplitMix64(uint64_t x);

/// A seed for sub-stream `stream` (a constant per purpose) and item `index` of `seed`.
uint64_t DeriveSeed(uint64_t seed, uint64_t stream, uint64_t index = 0);

/// Uniform in [0, 1) from a counter: depends only on (key, counter).
double HashUniform(uint64_t key, uint64_t counter);

/// Standard normal from a counter (Box-Muller on two hashed uniforms).
double HashNormal(uint64_t key, uint64_t counter);

/// Streams of randomness used in the project; each purpose gets its own.
enum class RngStream : uint64_t {
  kOccupancy = 1,
  kTilt = 2,
  kDepthNoise = 3,
  kPartJitter = 4,
  kDetector = 5,
  kPerception = 6,
  kCampaign = 7,
  kCalibration = 8,
  kDataset = 9,
  kAugment = 10,
  kDepthTexture = 11,
};

/// Sequential generator (xoshiro256**).
class Rng {
 public:
  explicit Rng(uint64_t seed);
  uint64_t Next();
  /// Uniform in [0, 1).
  double Uniform();
  /// Uniform in [lo, hi).
  double Uniform(double lo, double hi);
  /// Uniform integer in [0, n), n > 0, without modulo bias.
  uint64_t UniformInt(uint64_t n);
  /// Standard normal.
  double Normal();

 private:
  uint64_t s_[4];
};

}  // namespace traytwin
