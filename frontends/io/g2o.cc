// g2o pose-graph reader and writer. Record layouts follow g2o's types_slam2d
// (VertexSE2, EdgeSE2) and types_slam3d (VertexSE3, EdgeSE3) read/write
// methods, as also used by SE-Sync's read_g2o_file and the Ceres
// pose_graph_{2d,3d} examples: poses and measurements first, then the upper
// triangle of the information matrix row by row.
#include "frontends/io/g2o.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <climits>
#include <cmath>
#include <string_view>

#include "estimation/geometry/error.h"
#include "frontends/io/text_io.h"

namespace sightline::io {

namespace {

constexpr std::string_view kVertexSe2 = "VERTEX_SE2";
constexpr std::string_view kEdgeSe2 = "EDGE_SE2";
constexpr std::string_view kVertexSe3 = "VERTEX_SE3:QUAT";
constexpr std::string_view kEdgeSe3 = "EDGE_SE3:QUAT";
constexpr std::string_view kFix = "FIX";

// Accepted deviation of a quaternion's norm from 1 before it is normalised.
// The shipped benchmark files print quaternions with 6-7 significant digits
// (sphere2500.g2o: max |norm - 1| = 7.8e-7, smallGrid3D.g2o: 7.3e-8). A
// quaternion rounded to d decimals is off by at most 10^-d in norm, so 5e-3
// still accepts anything printed with 3 decimals, while a non-rotation (a
// zero quaternion, a missing component, angles typed instead of a
// quaternion) is far outside it.
constexpr double kQuaternionNormTolerance = 5e-3;

std::string EdgeName(std::string_view type, int from, int to) {
  return std::string(type) + " " + std::to_string(from) + "->" + std::to_string(to);
}

int ReadId(FieldCursor* c, const std::string& name) {
  return static_cast<int>(c->IntegerIn(name, INT_MIN, INT_MAX));
}

// Reads an upper triangle row by row (g2o's order) into a symmetric matrix
// and checks it is positive definite.
template <int N>
Eigen::Matrix<double, N, N> ReadInformation(FieldCursor* c, const std::string& path, int line,
                                            const std::string& what) {
  Eigen::Matrix<double, N, N> info;
  for (int r = 0; r < N; ++r) {
    for (int k = r; k < N; ++k) {
      const double v = c->Finite("I" + std::to_string(r + 1) + std::to_string(k + 1));
      info(r, k) = v;
      info(k, r) = v;
    }
  }
  // Cholesky succeeds exactly for (numerically) positive definite matrices;
  // the Mahalanobis cost e^T Omega e is meaningless otherwise.
  Eigen::LLT<Eigen::Matrix<double, N, N>> llt(info);
  if (llt.info() != Eigen::Success) {
    const double min_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, N, N>>(info, Eigen::EigenvaluesOnly)
            .eigenvalues()
            .minCoeff();
    throw InputError(path, line,
                     what + ": information matrix is not positive definite (smallest eigenvalue " +
                         FormatShort(min_eig) + ")");
  }
  return info;
}

// "x y z qx qy qz qw"; errors name 'what' ("EDGE_SE3:QUAT 0->1").
Pose3 ReadPose3(FieldCursor* c, const std::string& what) {
  const TranslationQuaternion p = ReadTranslationQuaternion(*c, kQuaternionNormTolerance, what);
  return MakePose3(p.translation, p.rotation.normalized());
}

class G2oParser {
 public:
  G2oParser(const std::string& path, const G2oReadOptions& options, G2oReadReport* report)
      : reader_(path), path_(path), options_(options), report_(report) {}

  G2oGraph Parse() {
    std::string line;
    bool any_content = false;
    while (reader_.Next(&line)) {
      if (IsBlankOrComment(line)) continue;
      any_content = true;
      const std::vector<std::string_view> fields = SplitFields(line);
      if (fields.empty()) continue;  // e.g. a stray '\r' between blanks
      const std::string_view type = fields[0];
      if (type == kVertexSe2) {
        SetDimension(2, type);
        ParseVertex2(fields);
      } else if (type == kEdgeSe2) {
        SetDimension(2, type);
        ParseEdge2(fields);
      } else if (type == kVertexSe3) {
        SetDimension(3, type);
        ParseVertex3(fields);
      } else if (type == kEdgeSe3) {
        SetDimension(3, type);
        ParseEdge3(fields);
      } else if (type == kFix) {
        ParseFix(fields);
      } else {
        // Other g2o types (PARAMS_SE2OFFSET, VERTEX_XY, landmarks, ...) are
        // not pose-graph records; count them so the caller can report them.
        ++report_->skipped_types[std::string(type)];
      }
    }
    if (!any_content) throw InputError(path_, 0, "empty file (no g2o records)");
    if (graph_.dimension == 0) {
      std::string skipped;
      for (const auto& [type, count] : report_->skipped_types) {
        skipped += (skipped.empty() ? "" : ", ") + type + " x" + std::to_string(count);
      }
      throw InputError(path_, 0,
                       "no VERTEX_SE2, EDGE_SE2, VERTEX_SE3:QUAT or EDGE_SE3:QUAT records" +
                           (skipped.empty() ? std::string() : " (skipped: " + skipped + ")"));
    }
    ResolveEdgeEndpoints();
    ResolveFixes();
    return std::move(graph_);
  }

 private:
  // g2o has no 2D/3D mixed graphs of these types; a mix means two files
  // were concatenated or the wrong file was chosen.
  void SetDimension(int dimension, std::string_view type) {
    if (graph_.dimension == 0) {
      graph_.dimension = dimension;
      dimension_line_ = reader_.line_number();
      return;
    }
    if (graph_.dimension != dimension) {
      reader_.Fail(std::string(type) + ": " + std::to_string(dimension) + "D record in a " +
                   std::to_string(graph_.dimension) + "D graph (line " +
                   std::to_string(dimension_line_) +
                   " started it); 2D and 3D records cannot be mixed");
    }
  }

  void AddVertexId(int id, std::string_view type) {
    const auto [it, inserted] = vertex_lines_.emplace(id, reader_.line_number());
    if (!inserted) {
      reader_.Fail(std::string(type) + ": duplicate vertex id " + std::to_string(id) +
                   " (first defined on line " + std::to_string(it->second) + ")");
    }
  }

  FieldCursor Cursor(const std::vector<std::string_view>& fields, std::string_view type) const {
    return FieldCursor(fields, path_, reader_.line_number(), std::string(type));
  }

  void ParseVertex2(const std::vector<std::string_view>& fields) {
    FieldCursor c = Cursor(fields, kVertexSe2);
    const int id = ReadId(&c, "id");
    const double x = c.Finite("x");
    const double y = c.Finite("y");
    const double theta = c.Finite("theta");
    c.ExpectEnd();
    AddVertexId(id, kVertexSe2);
    graph_.vertices2[id] = Pose2(x, y, theta);
  }

  void ParseEdge2(const std::vector<std::string_view>& fields) {
    graph_.edges2.push_back(
        ParseEdge<G2oEdge2>(fields, kEdgeSe2, [](FieldCursor* c, const std::string&) {
          const double dx = c->Finite("dx");
          const double dy = c->Finite("dy");
          const double dtheta = c->Finite("dtheta");
          return Pose2(dx, dy, dtheta);
        }));
  }

  void ParseVertex3(const std::vector<std::string_view>& fields) {
    FieldCursor c = Cursor(fields, kVertexSe3);
    const int id = ReadId(&c, "id");
    const Pose3 pose = ReadPose3(&c, std::string(kVertexSe3) + " " + std::to_string(id));
    c.ExpectEnd();
    AddVertexId(id, kVertexSe3);
    graph_.vertices3[id] = pose;
  }

  void ParseEdge3(const std::vector<std::string_view>& fields) {
    graph_.edges3.push_back(ParseEdge<G2oEdge3>(fields, kEdgeSe3, ReadPose3));
  }

  // "type from to <measurement> <information upper triangle>", the layout of
  // both edge types; read_measurement(cursor, edge name) reads the middle.
  template <typename Edge, typename ReadMeasurement>
  Edge ParseEdge(const std::vector<std::string_view>& fields, std::string_view type,
                 ReadMeasurement read_measurement) {
    constexpr int kDim = decltype(Edge::information)::RowsAtCompileTime;
    FieldCursor c = Cursor(fields, type);
    Edge e;
    e.line = reader_.line_number();
    e.from = ReadId(&c, "from id");
    e.to = ReadId(&c, "to id");
    const std::string name = EdgeName(type, e.from, e.to);
    e.measurement = read_measurement(&c, name);
    e.information = ReadInformation<kDim>(&c, path_, e.line, name);
    c.ExpectEnd();
    CheckSelfLoop(e.from, e.to, name);
    return e;
  }

  // FIX id [id ...] (g2o's gauge fixing; dpgo's ais2klinik has "FIX 0").
  void ParseFix(const std::vector<std::string_view>& fields) {
    FieldCursor c = Cursor(fields, kFix);
    if (c.remaining() == 0) c.Fail("no vertex id given");
    while (c.remaining() > 0) {
      const int id = ReadId(&c, "id");
      graph_.fixed.insert(id);
      fix_lines_.emplace(id, reader_.line_number());
    }
  }

  void CheckSelfLoop(int from, int to, const std::string& name) const {
    if (from == to) {
      reader_.Fail(name + ": self-loop (an edge must join two different vertices)");
    }
  }

  // Runs after the whole file so that edges may precede their vertices.
  void ResolveEdgeEndpoints() {
    const bool is3 = graph_.dimension == 3;
    const std::string vertex_type(is3 ? kVertexSe3 : kVertexSe2);
    auto resolve = [&](int id, int from, int to, int line) {
      if (vertex_lines_.count(id) != 0) return;
      if (!options_.allow_missing_vertices) {
        throw InputError(path_, line,
                         EdgeName(is3 ? kEdgeSe3 : kEdgeSe2, from, to) + ": vertex " +
                             std::to_string(id) + " has no " + vertex_type + " line");
      }
      vertex_lines_.emplace(id, 0);
      if (is3) {
        graph_.vertices3[id] = Pose3::Identity();
      } else {
        graph_.vertices2[id] = Pose2();
      }
      ++report_->created_vertices;
    };
    if (is3) {
      for (const G2oEdge3& e : graph_.edges3) {
        resolve(e.from, e.from, e.to, e.line);
        resolve(e.to, e.from, e.to, e.line);
      }
    } else {
      for (const G2oEdge2& e : graph_.edges2) {
        resolve(e.from, e.from, e.to, e.line);
        resolve(e.to, e.from, e.to, e.line);
      }
    }
  }

  void ResolveFixes() const {
    for (const auto& [id, line] : fix_lines_) {
      if (vertex_lines_.count(id) == 0) {
        throw InputError(
            path_, line,
            "FIX: unknown vertex id " + std::to_string(id) + " (no vertex or edge uses it)");
      }
    }
  }

  LineReader reader_;
  std::string path_;
  G2oReadOptions options_;
  G2oReadReport* report_;
  G2oGraph graph_;
  int dimension_line_ = 0;
  std::map<int, int> vertex_lines_;  // id -> defining line (0: created from an edge)
  std::map<int, int> fix_lines_;     // id -> first FIX line naming it
};

// Shortest exact text, so that reading the file back gives the same doubles.
// A NaN or infinity would make a file the reader rejects: refuse it here.
void AppendNumber(double v, const std::string& path, const std::string& what, std::string* out) {
  if (!std::isfinite(v)) throw InputError(path, 0, what + ": non-finite value " + FormatDouble(v));
  *out += ' ';
  *out += FormatDouble(v);
}

// Upper triangle row by row, the order ReadInformation expects.
template <int N>
void AppendInformation(const Eigen::Matrix<double, N, N>& info, const std::string& path,
                       const std::string& what, std::string* out) {
  for (int r = 0; r < N; ++r) {
    for (int k = r; k < N; ++k) {
      // Only the upper triangle is written; refusing asymmetric input keeps
      // the file from silently meaning something else than the graph.
      if (info(r, k) != info(k, r)) {
        throw InputError(path, 0, what + ": information matrix is not symmetric");
      }
      AppendNumber(info(r, k), path, what, out);
    }
  }
}

void AppendPose3(const Pose3& pose, const std::string& path, const std::string& what,
                 std::string* out) {
  for (double v : TranslationQuaternionFields(pose)) AppendNumber(v, path, what, out);
}

}  // namespace

G2oGraph ReadG2o(const std::string& path, const G2oReadOptions& options, G2oReadReport* report) {
  G2oReadReport local_report;
  G2oReadReport* r = report != nullptr ? report : &local_report;
  *r = G2oReadReport();
  G2oParser parser(path, options, r);
  return parser.Parse();
}

void WriteG2o(const G2oGraph& graph, const std::string& path) {
  if (graph.dimension != 2 && graph.dimension != 3) {
    // The reader rejects a file without pose records, so do not write one.
    throw InputError(path, 0,
                     "cannot write a g2o graph of dimension " + std::to_string(graph.dimension) +
                         " (expected 2 or 3)");
  }
  TextWriter writer(path);
  std::string line;
  if (graph.dimension == 2) {
    for (const auto& [id, p] : graph.vertices2) {
      const std::string what = std::string(kVertexSe2) + " " + std::to_string(id);
      line = what;
      for (double v : {p.x, p.y, p.yaw}) AppendNumber(v, path, what, &line);
      writer.WriteLine(line);
    }
  } else {
    for (const auto& [id, p] : graph.vertices3) {
      const std::string what = std::string(kVertexSe3) + " " + std::to_string(id);
      line = what;
      AppendPose3(p, path, what, &line);
      writer.WriteLine(line);
    }
  }
  for (int id : graph.fixed) writer.WriteLine(std::string(kFix) + " " + std::to_string(id));
  if (graph.dimension == 2) {
    for (const G2oEdge2& e : graph.edges2) {
      const std::string what = EdgeName(kEdgeSe2, e.from, e.to);
      line = std::string(kEdgeSe2) + " " + std::to_string(e.from) + " " + std::to_string(e.to);
      const Pose2& m = e.measurement;
      for (double v : {m.x, m.y, m.yaw}) AppendNumber(v, path, what, &line);
      AppendInformation<3>(e.information, path, what, &line);
      writer.WriteLine(line);
    }
  } else {
    for (const G2oEdge3& e : graph.edges3) {
      const std::string what = EdgeName(kEdgeSe3, e.from, e.to);
      line = std::string(kEdgeSe3) + " " + std::to_string(e.from) + " " + std::to_string(e.to);
      AppendPose3(e.measurement, path, what, &line);
      AppendInformation<6>(e.information, path, what, &line);
      writer.WriteLine(line);
    }
  }
  writer.Commit();
}

}  // namespace sightline::io
