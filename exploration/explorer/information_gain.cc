#include "exploration/explorer/information_gain.h"

#include <algorithm>
#include <memory>

#include "estimation/geometry/error.h"

namespace sightline::exploration {

GainEstimate ExpectedInformationGain(const std::vector<const Belief*>& beliefs,
                                     const std::vector<double>& entropies_now,
                                     const PlannedPath& path, int samples, Rng rng) {
  if (entropies_now.size() != beliefs.size()) {
    throw InputError("ExpectedInformationGain: one current entropy per belief is needed");
  }
  samples = std::max(1, samples);
  GainEstimate out;
  for (const Belief* b : beliefs) out.per_belief.push_back({b->Name(), 0.0});
  for (int k = 0; k < samples; ++k) {
    for (size_t i = 0; i < beliefs.size(); ++i) {
      std::unique_ptr<Belief> clone = beliefs[i]->Clone();
      Rng draw = rng.Fork(static_cast<uint64_t>(k) * 1000003u + i);
      clone->IntegratePredictedObservations(path, draw);
      out.per_belief[i].gain_nats += (entropies_now[i] - clone->Entropy()) / samples;
    }
  }
  for (const BeliefGain& g : out.per_belief) out.total_nats += g.gain_nats;
  return out;
}

}  // namespace sightline::exploration
