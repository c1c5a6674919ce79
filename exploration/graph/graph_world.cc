#include "exploration/graph/graph_world.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <utility>

#include "estimation/geometry/error.h"
#include "estimation/geometry/pose3.h"
#include "estimation/geometry/random.h"
#include "exploration/graph/delaunay.h"
#include "frontends/sim/world_gen.h"

namespace sightline::exploration {

namespace {

constexpr int8_t kFree = 0;
constexpr int8_t kBlocked = 100;
// Around the node square of a free-space world: room for the cameras.
constexpr double kOuterMarginM = 1.0;
// Camera mounts tried per node: directions, and shorter offsets when the
// nominal one is not free (hospital corridors are 2.8 m wide).
constexpr int kMountDirections = 16;
constexpr double kMountOffsetScales[] = {1.0, 0.8, 0.6};

// Drivable cells: free cells farther than 'clearance_m' (centre to centre)
// from every cell that is not free and from the map's border.
OccupancyMap DrivableCells(const OccupancyMap& map, double clearance_m) {
  const GridGeometry& g = map.geometry();
  OccupancyMap out(g, kBlocked);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (map.IsFree({x, y})) out.set({x, y}, kFree);
    }
  }
  const int r = static_cast<int>(std::ceil(clearance_m / g.resolution_m));
  const double r2 = std::pow(clearance_m / g.resolution_m, 2);
  const auto block_disc = [&](int cx, int cy) {
    for (int dy = -r; dy <= r; ++dy) {
      for (int dx = -r; dx <= r; ++dx) {
        const CellIndex c{cx + dx, cy + dy};
        if (dx * dx + dy * dy <= r2 && g.Contains(c)) out.set(c, kBlocked);
      }
    }
  };
  // Only the boundary of the non-free space matters: its interior is
  // farther from every free cell.
  for (int y = -1; y <= g.height; ++y) {
    for (int x = -1; x <= g.width; ++x) {
      const CellIndex c{x, y};
      if (g.Contains(c) && map.IsFree(c)) continue;
      bool next_to_free = false;
      for (const CellIndex n :
           {CellIndex{x + 1, y}, CellIndex{x - 1, y}, CellIndex{x, y + 1}, CellIndex{x, y - 1}}) {
        next_to_free = next_to_free || (g.Contains(n) && map.IsFree(n));
      }
      if (next_to_free) block_disc(x, y);
    }
  }
  return out;
}

// A square of open floor (free, with a one-cell wall around it) holding the
// nodes in [0, side]^2 and their cameras.
OccupancyMap OpenFloor(double side_m, double margin_m, double resolution_m) {
  GridGeometry g;
  g.resolution_m = resolution_m;
  g.origin_m = Eigen::Vector2d(-margin_m, -margin_m);
  g.width = g.height = static_cast<int>(std::ceil((side_m + 2.0 * margin_m) / resolution_m));
  OccupancyMap map(g, kFree);
  for (int i = 0; i < g.width; ++i) {
    map.set({i, 0}, kBlocked);
    map.set({i, g.height - 1}, kBlocked);
    map.set({0, i}, kBlocked);
    map.set({g.width - 1, i}, kBlocked);
  }
  return map;
}

CameraSpec NodeCamera(int index, const Eigen::Vector2d& node, const Eigen::Vector2d& mount,
                      const GraphWorldOptions& o) {
  CameraSpec camera;
  char id[16];
  std::snprintf(id, sizeof(id), "cam%02d", index);
  camera.id = id;
  // The camera of the generated worlds (640 x 480, 70 deg, mild barrel
  // distortion), so that both kinds of synthetic world share one model.
  static const CameraIntrinsics kIntrinsics =
      sim::GenerateWorld(sim::GeneratedWorldOptions()).cameras.front().intrinsics;
  camera.intrinsics = kIntrinsics;
  camera.max_detection_range_m = o.camera_range_m;
  camera.pose_map_camera = LookAt(Eigen::Vector3d(mount.x(), mount.y(), o.camera_height_m),
                                  Eigen::Vector3d(node.x(), node.y(), o.look_at_height_m));
  return camera;
}

// Tags on the faces of a regular prism around the robot's centre.
TargetModel MastTarget(const GraphWorldOptions& o) {
  TargetModel target;
  target.family = "tag36h11";
  // The faces' distance from the centre: the tags fit side by side.
  const double apothem = 0.5 * o.tag_size_m / std::tan(M_PI / o.target_faces) + 0.01;
  for (int i = 0; i < o.target_faces; ++i) {
    const double facing = 2.0 * M_PI * i / o.target_faces;
    const Eigen::Vector3d out(std::cos(facing), std::sin(facing), 0.0);
    const Eigen::Vector3d centre = apothem * out + Eigen::Vector3d(0, 0, o.tag_height_m);
    TargetTag tag;
    tag.id = i;
    tag.size_m = o.tag_size_m;
    tag.pose_robot_tag = LookAt(centre, centre - out);  // the printed face looks along 'out'
    target.tags.push_back(tag);
  }
  return target;
}

// Kruskal's minimum spanning forest over 'candidates' (i, j), by length.
std::vector<std::pair<int, int>> SpanningForest(const std::vector<Eigen::Vector2d>& nodes,
                                                std::vector<std::pair<int, int>> candidates) {
  std::stable_sort(candidates.begin(), candidates.end(), [&](const auto& a, const auto& b) {
    return (nodes[a.first] - nodes[a.second]).norm() < (nodes[b.first] - nodes[b.second]).norm();
  });
  std::vector<int> root(nodes.size());
  std::iota(root.begin(), root.end(), 0);
  const auto find = [&](int v) {
    while (root[static_cast<size_t>(v)] != v) {
      root[static_cast<size_t>(v)] = root[static_cast<size_t>(root[static_cast<size_t>(v)])];
      v = root[static_cast<size_t>(v)];
    }
    return v;
  };
  std::vector<std::pair<int, int>> tree;
  for (const auto& [a, b] : candidates) {
    const int ra = find(a), rb = find(b);
    if (ra == rb) continue;
    root[static_cast<size_t>(ra)] = rb;
    tree.emplace_back(a, b);
  }
  return tree;
}

// Rejection sampling of 'n' points at least 'min_separation_m' apart from
// 'draw()', each (after the first) accepted only if 'linked(p, q)' holds for
// some point q already taken; false when 'max_draws' draws did not suffice.
template <typename Draw, typename Linked>
bool SampleSeparated(int n, double min_separation_m, int max_draws, Draw&& draw, Linked&& linked,
                     std::vector<Eigen::Vector2d>* points) {
  points->clear();
  for (int k = 0; k < max_draws && static_cast<int>(points->size()) < n; ++k) {
    const Eigen::Vector2d p = draw();
    bool far = true, link = points->empty();
    for (const Eigen::Vector2d& q : *points) {
      far = far && (p - q).norm() >= min_separation_m;
      link = link || linked(p, q);
    }
    if (far && link) points->push_back(p);
  }
  return static_cast<int>(points->size()) == n;
}

// The cells of the drivable component around a random drivable cell, grown
// breadth-first until they cover 'area_m2' (or the whole component).
std::vector<CellIndex> GrowRegion(const OccupancyMap& drivable, double area_m2, Rng& rng) {
  const GridGeometry& g = drivable.geometry();
  std::vector<size_t> free_cells;
  for (size_t i = 0; i < drivable.cells().size(); ++i) {
    if (drivable.cells()[i] == kFree) free_cells.push_back(i);
  }
  if (free_cells.empty()) return {};
  const size_t seed = free_cells[rng.UniformIndex(free_cells.size())];
  std::vector<uint8_t> seen(drivable.cells().size(), 0);
  std::vector<CellIndex> region = {{static_cast<int>(seed % static_cast<size_t>(g.width)),
                                    static_cast<int>(seed / static_cast<size_t>(g.width))}};
  seen[seed] = 1;
  const size_t wanted = static_cast<size_t>(std::ceil(area_m2 / g.CellArea()));
  for (size_t head = 0; head < region.size() && region.size() < wanted; ++head) {
    const CellIndex c = region[head];
    for (const CellIndex n : {CellIndex{c.x + 1, c.y}, CellIndex{c.x - 1, c.y},
                              CellIndex{c.x, c.y + 1}, CellIndex{c.x, c.y - 1}}) {
      if (!g.Contains(n) || seen[g.Index(n)] || drivable.at(n) != kFree) continue;
      seen[g.Index(n)] = 1;
      region.push_back(n);
    }
  }
  return region;
}

// A camera mount for 'node': the first of the candidate points around it
// (directions from a random start, then shorter offsets) over free floor
// with a line of sight to the node.
bool FindMount(const OccupancyMap& map, const Eigen::Vector2d& node, const GraphWorldOptions& o,
               Rng& rng, Eigen::Vector2d* mount) {
  const double start = rng.Uniform(0.0, 2.0 * M_PI);
  for (const double scale : kMountOffsetScales) {
    for (int k = 0; k < kMountDirections; ++k) {
      const double a = start + 2.0 * M_PI * k / kMountDirections;
      const Eigen::Vector2d p =
          node + scale * o.camera_offset_m * Eigen::Vector2d(std::cos(a), std::sin(a));
      if (map.IsFreeAt(p) && map.LineOfSight(p, node)) {
        *mount = p;
        return true;
      }
    }
  }
  return false;
}

}  // namespace

const char* GraphKindName(GraphKind kind) {
  switch (kind) {
    case GraphKind::kComplete:
      return "complete";
    case GraphKind::kDelaunay:
      return "delaunay";
    case GraphKind::kHospital:
      return "hospital";
  }
  return "?";
}

bool GraphWorldOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  auto positive = [](double v) { return v > 0.0 && std::isfinite(v); };
  if (num_nodes < 2) return fail("num_nodes must be >= 2");
  if (!positive(area_per_node_m2)) return fail("area_per_node_m2 must be > 0");
  if (!(min_separation_m >= 0.0)) return fail("min_separation_m must be >= 0");
  if (!positive(map_resolution_m)) return fail("map_resolution_m must be > 0");
  if (!positive(odometry_step_m)) return fail("odometry_step_m must be > 0");
  if (!positive(camera_height_m) || !positive(camera_offset_m) || !positive(camera_range_m)) {
    return fail("camera height, offset and range must be > 0");
  }
  if (!std::isfinite(look_at_height_m)) return fail("look_at_height_m must be finite");
  if (target_faces < 3) return fail("target_faces must be >= 3");
  if (!positive(tag_size_m) || !positive(robot_radius_m)) {
    return fail("tag size and robot radius must be > 0");
  }
  if (!odometry_noise.IsValid()) return fail("odometry alphas must be >= 0 and finite");
  if (!positive(pixel_noise_stddev_px)) return fail("pixel_noise_stddev_px must be > 0");
  if (max_attempts < 1) return fail("max_attempts must be >= 1");
  return true;
}

bool Drivable(const OccupancyMap& drivable, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return drivable.IsFreeAt(a) && drivable.IsFreeAt(b) && drivable.LineOfSight(a, b);
}

HospitalMap PrepareHospitalMap(const OccupancyMap& map, double clearance_m,
                               const std::string& source) {
  if (map.empty()) throw InputError(source, 0, "the hospital map is empty");
  HospitalMap h;
  h.map = std::make_shared<const OccupancyMap>(map);
  h.drivable = std::make_shared<const OccupancyMap>(DrivableCells(map, clearance_m));
  h.source = source;
  return h;
}

GraphWorld GenerateGraphWorld(const GraphWorldOptions& options, uint64_t seed,
                              const HospitalMap* hospital) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("graph world options: " + why);
  if (options.kind == GraphKind::kHospital && (hospital == nullptr || !hospital->map)) {
    throw InputError("graph world: a hospital graph needs the hospital map");
  }
  const int n = options.num_nodes;
  const double clearance = options.robot_radius_m + 0.1;
  Rng rng(seed);
  GraphWorld out;
  out.kind = options.kind;
  out.seed = seed;

  std::shared_ptr<const OccupancyMap> map, drivable;
  double side = 0.0;
  if (options.kind == GraphKind::kHospital) {
    map = hospital->map;
    drivable = hospital->drivable;
  } else {
    side = std::sqrt(n * options.area_per_node_m2);
    map = std::make_shared<const OccupancyMap>(
        OpenFloor(side, options.camera_offset_m + kOuterMarginM, options.map_resolution_m));
    drivable = std::make_shared<const OccupancyMap>(DrivableCells(*map, clearance));
  }

  std::vector<Eigen::Vector2d> nodes;
  std::vector<std::pair<int, int>> edges;
  std::vector<Eigen::Vector2d> mounts;
  bool ok = false;
  for (int attempt = 0; attempt < options.max_attempts && !ok; ++attempt) {
    Rng attempt_rng = rng.Fork(static_cast<uint64_t>(attempt));
    if (options.kind == GraphKind::kHospital) {
      const std::vector<CellIndex> region =
          GrowRegion(*drivable, n * options.area_per_node_m2, attempt_rng);
      if (region.empty()) break;
      const GridGeometry& g = drivable->geometry();
      const auto draw = [&]() {
        const CellIndex c = region[attempt_rng.UniformIndex(region.size())];
        return g.CellCenter(c);
      };
      // "Stochastically selected sample locations which were mutually
      // visible" (Sec. V-B): a sample is kept only if it sees a node already
      // taken, so the visibility graph is connected.
      const auto visible = [&](const Eigen::Vector2d& p, const Eigen::Vector2d& q) {
        return Drivable(*drivable, p, q);
      };
      if (!SampleSeparated(n, options.min_separation_m, 100 * n, draw, visible, &nodes)) continue;
    } else {
      const auto draw = [&]() {
        return Eigen::Vector2d(attempt_rng.Uniform(0.0, side), attempt_rng.Uniform(0.0, side));
      };
      const auto any = [](const Eigen::Vector2d&, const Eigen::Vector2d&) { return true; };
      if (!SampleSeparated(n, options.min_separation_m, 100 * n, draw, any, &nodes)) continue;
    }
    // Edges.
    edges.clear();
    if (options.kind == GraphKind::kComplete) {
      for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) edges.emplace_back(i, j);
      }
    } else if (options.kind == GraphKind::kDelaunay) {
      edges = DelaunayEdges(nodes);
    } else {
      // The triangulation's edges between mutually visible nodes, plus the
      // shortest visible links that join what walls cut apart (a spanning
      // forest of the visibility graph, so that the graph is connected
      // whenever the visibility graph is).
      std::vector<std::pair<int, int>> visible;
      for (int i = 0; i < n; ++i) {
        for (int j = i + 1; j < n; ++j) {
          if (Drivable(*drivable, nodes[static_cast<size_t>(i)], nodes[static_cast<size_t>(j)])) {
            visible.emplace_back(i, j);
          }
        }
      }
      for (const auto& e : DelaunayEdges(nodes)) {
        if (std::binary_search(visible.begin(), visible.end(), e)) edges.push_back(e);
      }
      for (const auto& e : SpanningForest(nodes, visible)) edges.push_back(e);
      std::sort(edges.begin(), edges.end());
      edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    }
    if (static_cast<int>(SpanningForest(nodes, edges).size()) != n - 1) continue;  // disconnected
    // A camera for every node.
    mounts.clear();
    Rng mount_rng = attempt_rng.Fork(1);
    for (const Eigen::Vector2d& p : nodes) {
      Eigen::Vector2d m;
      if (!FindMount(*map, p, options, mount_rng, &m)) break;
      mounts.push_back(m);
    }
    ok = static_cast<int>(mounts.size()) == n;
  }
  if (!ok) {
    throw InputError(std::string("graph world: no connected ") + GraphKindName(options.kind) +
                     " graph of " + std::to_string(n) + " nodes with a camera at every node in " +
                     std::to_string(options.max_attempts) + " attempts (seed " +
                     std::to_string(seed) + ")");
  }

  out.graph.nodes = nodes;
  out.graph.edges.assign(nodes.size(), {});
  for (const auto& [a, b] : edges) out.graph.AddStraightEdge(a, b, options.odometry_step_m);
  // Neighbours nearest first: the order the strategies break ties in.
  for (auto& list : out.graph.edges) {
    std::stable_sort(list.begin(), list.end(),
                     [](const PlaceGraph::Edge& a, const PlaceGraph::Edge& b) {
                       return a.length_m < b.length_m;
                     });
  }
  out.drivable = drivable;
  out.odometry_step_m = options.odometry_step_m;

  World& w = out.world;
  w.name = std::string("graph_") + GraphKindName(options.kind) + "_" + std::to_string(seed);
  w.map_path = options.kind == GraphKind::kHospital ? hospital->source : "";
  w.map = *map;
  for (int i = 0; i < n; ++i) {
    w.cameras.push_back(
        NodeCamera(i, nodes[static_cast<size_t>(i)], mounts[static_cast<size_t>(i)], options));
  }
  w.target = MastTarget(options);
  w.start_pose_map_robot = Pose2(nodes[0].x(), nodes[0].y(), 0.0);
  w.robot_radius_m = options.robot_radius_m;
  w.odometry_noise = options.odometry_noise;
  w.pixel_noise_stddev_px = options.pixel_noise_stddev_px;
  return out;
}

}  // namespace sightline::exploration
