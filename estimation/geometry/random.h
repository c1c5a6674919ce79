// Seeded randomness (DESIGN.md: every random choice takes an explicit seeded
// generator). std::mt19937_64's output sequence is fixed by the standard, but
// std::normal_distribution's is not, so Gaussians are drawn here (Marsaglia
// polar method) to keep runs identical across standard libraries.
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_RANDOM_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_RANDOM_H_

#include <cstdint>
#include <random>

namespace sightline {

class Rng {
 public:
  explicit Rng(uint64_t seed) : engine_(seed), seed_(seed) {}

  uint64_t NextU64() { return engine_(); }
  // Uniform in [0, 1).
  double Uniform() { return static_cast<double>(engine_() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n), n > 0.
  uint64_t UniformIndex(uint64_t n);
  // Standard normal.
  double Gaussian();
  double Gaussian(double mean, double stddev) { return mean + stddev * Gaussian(); }

  // An independent generator for sub-stream 'stream' (a particle, a trial, a
  // camera), derived from this generator's seed only, so work split over
  // threads draws the same numbers whatever the thread count.
  Rng Fork(uint64_t stream) const;

  uint64_t seed() const { return seed_; }

 private:
  std::mt19937_64 engine_;
  uint64_t seed_;
  bool has_spare_ = false;
  double spare_ = 0.0;
};

// SplitMix64 finalizer (Steele, Lea, Flood 2014), used to derive seeds.
uint64_t MixSeed(uint64_t x);

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_RANDOM_H_
