// Expected information gain of an action over the shared Belief interface
// (Stachniss et al. 2005, Sec. V, Eq. 15-20, applied to every filter):
//   E[I(a)] = sum over beliefs b of  H(b) - H(b after the observations
//             predicted along a's path),
// each filter cloned (cheap: clones share what they do not change) and
// asked to integrate its own predictions. The RBPF draws the particle whose
// map generates the predicted scans (Eq. 20), so its estimate is random;
// 'samples' > 1 averages K draws, which the paper suggests when computing
// time allows. The code never asks which filter it holds.
#ifndef SIGHTLINE_EXPLORATION_EXPLORER_INFORMATION_GAIN_H_
#define SIGHTLINE_EXPLORATION_EXPLORER_INFORMATION_GAIN_H_

#include <string>
#include <vector>

#include "estimation/belief/belief.h"
#include "estimation/geometry/random.h"

namespace sightline::exploration {

struct BeliefGain {
  std::string belief;  // Belief::Name()
  double gain_nats = 0.0;
};

struct GainEstimate {
  double total_nats = 0.0;
  std::vector<BeliefGain> per_belief;  // in the order of the beliefs given
};

// 'entropies_now' are the beliefs' current entropies (computed once per
// decision, not once per action). Deterministic for a given 'rng' state.
GainEstimate ExpectedInformationGain(const std::vector<const Belief*>& beliefs,
                                     const std::vector<double>& entropies_now,
                                     const PlannedPath& path, int samples, Rng rng);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_EXPLORER_INFORMATION_GAIN_H_
