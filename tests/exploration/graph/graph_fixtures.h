// Shared fixtures of the graph exploration tests: the shipped hospital floor
// plan, prepared once, and seeded graph worlds on it or on open floor.
#ifndef SIGHTLINE_TESTS_EXPLORATION_GRAPH_GRAPH_FIXTURES_H_
#define SIGHTLINE_TESTS_EXPLORATION_GRAPH_GRAPH_FIXTURES_H_

#include <memory>

#include "exploration/graph/graph_world.h"
#include "frontends/io/map_server.h"
#include "tests/support/test_support.h"

namespace sightline::exploration {

inline const HospitalMap& TestHospital() {
  static const HospitalMap* h = [] {
    const io::LoadedMap loaded =
        io::ReadMapServer(testing::DataPath("maps/hospital/hospital_trinary.yaml"));
    return new HospitalMap(PrepareHospitalMap(loaded.map, 0.35, "hospital"));
  }();
  return *h;
}

inline std::shared_ptr<const GraphWorld> TestWorld(GraphKind kind, int n, uint64_t seed) {
  GraphWorldOptions o;
  o.kind = kind;
  o.num_nodes = n;
  return std::make_shared<const GraphWorld>(GenerateGraphWorld(o, seed, &TestHospital()));
}

}  // namespace sightline::exploration

#endif  // SIGHTLINE_TESTS_EXPLORATION_GRAPH_GRAPH_FIXTURES_H_
