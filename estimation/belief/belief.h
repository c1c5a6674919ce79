// The shared belief interface (DESIGN.md): what exploration reasons about.
// Both filters implement it (the RBPF grid mapper, estimation/rbpf; the
// camera-network EKF, estimation/camnet), so the utility of an action is
//   E[I(a)] = sum over beliefs b of  H(b) - H(b after IntegratePredictedObservations(a))
// without the utility code asking which filter it holds (Stachniss et al.
// 2005, Eq. 15-20, applied to each filter). Entropies are in nats so gains add.
#ifndef SIGHTLINE_ESTIMATION_BELIEF_BELIEF_H_
#define SIGHTLINE_ESTIMATION_BELIEF_BELIEF_H_

#include <memory>
#include <string>
#include <vector>

#include "estimation/geometry/pose2.h"
#include "estimation/geometry/random.h"

namespace sightline {

// A planned path: robot poses in the map frame, densely spaced (the first is
// where the robot is now), along which a belief predicts its observations.
struct PlannedPath {
  std::vector<Pose2> poses_map_robot;
  double LengthM() const {
    double length = 0.0;
    for (size_t i = 1; i < poses_map_robot.size(); ++i) {
      length += (poses_map_robot[i].translation() - poses_map_robot[i - 1].translation()).norm();
    }
    return length;
  }
};

class Belief {
 public:
  virtual ~Belief() = default;
  virtual std::string Name() const = 0;
  // Entropy of the posterior, nats.
  virtual double Entropy() const = 0;
  // A copy that evolves independently; cheap: immutable state is shared.
  virtual std::unique_ptr<Belief> Clone() const = 0;
  // Integrates the observations this belief predicts it would receive while
  // the robot follows 'path' (ray casts in a sampled particle's map for the
  // RBPF; detections by the cameras whose view the path crosses for the EKF).
  virtual void IntegratePredictedObservations(const PlannedPath& path, Rng& rng) = 0;
};

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_BELIEF_BELIEF_H_
