#include "estimation/smoother/g2o_mode.h"

#include <chrono>
#include <cmath>
#include <deque>

#include "estimation/geometry/error.h"
#include "estimation/smoother/chordal.h"

namespace sightline::smoother {

namespace {

// What differs between 2D and 3D graphs; everything else is shared below.
struct Traits2 {
  static constexpr int kDim = 2;
  using Pose = Pose2;
  using Edge = io::G2oEdge2;
  static std::map<int, Pose2>& Vertices(io::G2oGraph& g) { return g.vertices2; }
  static const std::map<int, Pose2>& Vertices(const io::G2oGraph& g) { return g.vertices2; }
  static const std::vector<Edge>& Edges(const io::G2oGraph& g) { return g.edges2; }
  static Pose2 Compose(const Pose2& a, const Pose2& b) { return a * b; }
  static Pose2 Inverse(const Pose2& a) { return a.Inverse(); }
  static ChordalEdge<2> ToChordal(const Edge& e) {
    ChordalEdge<2> c;
    c.rotation = e.measurement.rotation();
    c.translation = e.measurement.translation();
    const SeSyncWeights w = SeSyncWeights2(e.information);
    c.kappa = w.kappa;
    c.tau = w.tau;
    return c;
  }
  static Pose2 FromChordal(const ChordalPose<2>& p) {
    return Pose2(p.translation.x(), p.translation.y(),
                 std::atan2(p.rotation(1, 0), p.rotation(0, 0)));
  }
  static void AddPose(PoseGraphSmoother* s, int id, const Pose2& p) { s->AddPose2(id, p); }
  static Pose2 ReadPose(const PoseGraphSmoother& s, int id) { return s.pose2(id); }
  static void AddEdge(PoseGraphSmoother* s, const Edge& e, G2oCost cost, const RobustLoss& loss) {
    if (cost == G2oCost::kSeSync) {
      s->AddSeSyncRelativePose2(e.from, e.to, e.measurement, SeSyncWeights2(e.information), loss);
    } else {
      s->AddRelativePose2(e.from, e.to, e.measurement, e.information, loss);
    }
  }
};

struct Traits3 {
  static constexpr int kDim = 3;
  using Pose = Pose3;
  using Edge = io::G2oEdge3;
  static std::map<int, Pose3>& Vertices(io::G2oGraph& g) { return g.vertices3; }
  static const std::map<int, Pose3>& Vertices(const io::G2oGraph& g) { return g.vertices3; }
  static const std::vector<Edge>& Edges(const io::G2oGraph& g) { return g.edges3; }
  static Pose3 Compose(const Pose3& a, const Pose3& b) { return a * b; }
  static Pose3 Inverse(const Pose3& a) { return a.inverse(); }
  static ChordalEdge<3> ToChordal(const Edge& e) {
    ChordalEdge<3> c;
    c.rotation = e.measurement.rotation();
    c.translation = e.measurement.translation();
    const SeSyncWeights w = SeSyncWeights3(e.information);
    c.kappa = w.kappa;
    c.tau = w.tau;
    return c;
  }
  static Pose3 FromChordal(const ChordalPose<3>& p) {
    Pose3 out = Pose3::Identity();
    out.linear() = p.rotation;
    out.translation() = p.translation;
    return out;
  }
  static void AddPose(PoseGraphSmoother* s, int id, const Pose3& p) { s->AddPose3(id, p); }
  static Pose3 ReadPose(const PoseGraphSmoother& s, int id) { return s.pose3(id); }
  static void AddEdge(PoseGraphSmoother* s, const Edge& e, G2oCost cost, const RobustLoss& loss) {
    if (cost == G2oCost::kSeSync) {
      s->AddSeSyncRelativePose3(e.from, e.to, e.measurement, SeSyncWeights3(e.information), loss);
    } else {
      s->AddRelativePose3(e.from, e.to, e.measurement, e.information, loss);
    }
  }
};

std::vector<int> FixedIds(const io::G2oGraph& graph, const std::vector<int>& ids) {
  if (!graph.fixed.empty()) return {graph.fixed.begin(), graph.fixed.end()};
  if (ids.empty()) return {};
  return {ids.front()};
}

template <typename Tr>
void Initialize(io::G2oGraph* graph, G2oInit init, const std::string& source) {
  auto& vertices = Tr::Vertices(*graph);
  const auto& edges = Tr::Edges(*graph);
  std::vector<int> ids;
  std::map<int, int> index;
  for (const auto& [id, pose] : vertices) {
    index[id] = static_cast<int>(ids.size());
    ids.push_back(id);
  }
  if (ids.empty()) return;
  const int n = static_cast<int>(ids.size());
  const int anchor_id = FixedIds(*graph, ids).front();
  const int anchor = index.at(anchor_id);

  // Breadth-first spanning tree from the anchor, edges in file order: the
  // odometry initialisation, and the connectivity check of every mode.
  std::vector<std::vector<std::pair<int, int>>> adjacent(n);  // (edge index, neighbour)
  for (size_t k = 0; k < edges.size(); ++k) {
    const int i = index.at(edges[k].from), j = index.at(edges[k].to);
    adjacent[i].emplace_back(static_cast<int>(k), j);
    adjacent[j].emplace_back(static_cast<int>(k), i);
  }
  std::vector<typename Tr::Pose> tree(n);
  std::vector<bool> reached(n, false);
  tree[anchor] = vertices.at(anchor_id);
  reached[anchor] = true;
  std::deque<int> queue{anchor};
  int reached_count = 1;
  while (!queue.empty()) {
    const int v = queue.front();
    queue.pop_front();
    for (const auto& [k, w] : adjacent[v]) {
      if (reached[w]) continue;
      const auto& e = edges[k];
      // Edge from -> to measures T_from^-1 T_to.
      tree[w] = index.at(e.from) == v ? Tr::Compose(tree[v], e.measurement)
                                      : Tr::Compose(tree[v], Tr::Inverse(e.measurement));
      reached[w] = true;
      ++reached_count;
      queue.push_back(w);
    }
  }
  if (reached_count != n) {
    int first_unreached = 0;
    while (reached[first_unreached]) ++first_unreached;
    throw InputError(source, 0,
                     "the pose graph is not connected: " + std::to_string(n - reached_count) +
                         " of " + std::to_string(n) + " vertices (e.g. vertex " +
                         std::to_string(ids[first_unreached]) +
                         ") have no path of edges to vertex " + std::to_string(anchor_id));
  }
  if (init == G2oInit::kFile) return;
  if (init == G2oInit::kOdometry) {
    for (int v = 0; v < n; ++v) vertices[ids[v]] = tree[v];
    return;
  }

  std::vector<ChordalEdge<Tr::kDim>> chordal_edges;
  chordal_edges.reserve(edges.size());
  for (const auto& e : edges) {
    ChordalEdge<Tr::kDim> c = Tr::ToChordal(e);
    c.i = index.at(e.from);
    c.j = index.at(e.to);
    chordal_edges.push_back(c);
  }
  std::vector<ChordalPose<Tr::kDim>> poses;
  if (!ChordalInitialization<Tr::kDim>(n, chordal_edges, anchor, &poses)) {
    throw InputError(source, 0, "chordal initialization failed: a linear system is singular");
  }
  // The chordal solution has the anchor at the identity; move it to the
  // anchor's file pose so that --init does not change the gauge.
  const typename Tr::Pose align = vertices.at(anchor_id);
  for (int v = 0; v < n; ++v) {
    vertices[ids[v]] = Tr::Compose(align, Tr::FromChordal(poses[v]));
  }
}

template <typename Tr>
std::vector<int> Build(const io::G2oGraph& graph, G2oCost cost, const RobustLoss& loss,
                       PoseGraphSmoother* s) {
  std::vector<int> ids;
  for (const auto& [id, pose] : Tr::Vertices(graph)) {
    Tr::AddPose(s, id, pose);
    ids.push_back(id);
  }
  for (const auto& e : Tr::Edges(graph)) Tr::AddEdge(s, e, cost, loss);
  const std::vector<int> fixed = FixedIds(graph, ids);
  for (int id : fixed) s->SetConstant(id);
  return fixed;
}

template <typename Tr>
G2oSolveResult Solve(io::G2oGraph* graph, const G2oSolveOptions& options,
                     const std::string& source) {
  G2oSolveResult result;
  const auto start = std::chrono::steady_clock::now();
  Initialize<Tr>(graph, options.init, source);
  result.init_time_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  PoseGraphSmoother s;
  result.fixed_ids = Build<Tr>(*graph, options.cost, options.loss, &s);
  result.summary = s.Solve(options.solver);
  for (auto& [id, pose] : Tr::Vertices(*graph)) pose = Tr::ReadPose(s, id);
  return result;
}

}  // namespace

const char* G2oInitName(G2oInit init) {
  switch (init) {
    case G2oInit::kFile:
      return "file";
    case G2oInit::kOdometry:
      return "odometry";
    case G2oInit::kChordal:
      return "chordal";
  }
  return "?";
}

const char* G2oCostName(G2oCost cost) {
  return cost == G2oCost::kSeSync ? "sesync" : "mahalanobis";
}

bool ParseG2oInit(const std::string& name, G2oInit* init) {
  for (G2oInit i : {G2oInit::kFile, G2oInit::kOdometry, G2oInit::kChordal}) {
    if (name == G2oInitName(i)) {
      *init = i;
      return true;
    }
  }
  return false;
}

bool ParseG2oCost(const std::string& name, G2oCost* cost) {
  for (G2oCost c : {G2oCost::kMahalanobis, G2oCost::kSeSync}) {
    if (name == G2oCostName(c)) {
      *cost = c;
      return true;
    }
  }
  return false;
}

void InitializeG2oGraph(io::G2oGraph* graph, G2oInit init, const std::string& source) {
  if (graph->dimension == 3) {
    Initialize<Traits3>(graph, init, source);
  } else {
    Initialize<Traits2>(graph, init, source);
  }
}

G2oSolveResult SolveG2oGraph(io::G2oGraph* graph, const G2oSolveOptions& options,
                             const std::string& source) {
  if (graph->dimension == 3) return Solve<Traits3>(graph, options, source);
  return Solve<Traits2>(graph, options, source);
}

double EvaluateG2oCost(const io::G2oGraph& graph, G2oCost cost) {
  PoseGraphSmoother s;
  if (graph.dimension == 3) {
    Build<Traits3>(graph, cost, RobustLoss(), &s);
  } else {
    Build<Traits2>(graph, cost, RobustLoss(), &s);
  }
  return s.Cost();
}

}  // namespace sightline::smoother
