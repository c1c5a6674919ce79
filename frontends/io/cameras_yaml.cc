// cameras.yaml reader and writer (layout in cameras_yaml.h). The camera
// matrix is OpenCV's row-major K = [fx 0 cx; 0 fy cy; 0 0 1] and the
// distortion OpenCV's (k1, k2, p1, p2, k3), as cv::calibrateCamera returns
// them; the quaternion is Eigen's/ROS's (x, y, z, w) order.
#include "frontends/io/cameras_yaml.h"

#include <yaml-cpp/yaml.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <array>
#include <climits>
#include <cmath>
#include <map>
#include <set>

#include "estimation/geometry/error.h"
#include "frontends/io/text_io.h"
#include "frontends/io/yaml_fields.h"

namespace sightline::io {

namespace {

// Hand-edited files carry quaternions rounded to a few decimals; rounding
// to d decimals moves the norm by at most 10^-d, so 5e-3 accepts 3 decimals
// and rejects anything that is not meant as a rotation.
constexpr double kQuaternionNormTolerance = 5e-3;
// Relative tolerances for the covariance: printed values may differ in the
// last digits, and an estimator's PSD covariance can have eigenvalues that
// are negative at rounding level.
constexpr double kCovarianceSymmetryTolerance = 1e-9;
constexpr double kCovarianceEigenTolerance = 1e-9;

const std::set<std::string>& CameraKeys() {
  static const std::set<std::string> keys = {
      "id",           "status",     "resolution", "camera_matrix", "distortion",
      "T_map_camera", "covariance", "detections", "max_range"};
  return keys;
}

// The cameras format on top of the shared YAML checks.
class Parser : public YamlFile {
 public:
  using YamlFile::YamlFile;

  std::vector<CameraRecord> Parse() {
    const YAML::Node root = Load();
    if (root.IsNull()) throw InputError(path(), 0, "empty file (expected a 'cameras' list)");
    if (!root.IsMap()) Fail(root, "expected a mapping with a 'cameras' list");
    CheckDuplicateKeys(root);
    const YAML::Node list = root["cameras"];
    if (!list.IsDefined()) FailMissingKey(root, "cameras");
    // "cameras:" with nothing after it is an empty network, as is "[]".
    if (list.IsNull()) return {};
    if (!list.IsSequence()) Fail(list, "'cameras' must be a list");

    std::vector<CameraRecord> out;
    std::map<std::string, int> id_lines;
    for (const YAML::Node& entry : list) {
      set_context("");
      CameraRecord r = ParseCamera(entry);
      const auto [it, inserted] = id_lines.emplace(r.camera.id, Line(entry["id"]));
      if (!inserted) {
        set_context("");
        Fail(entry["id"], "duplicate camera id '" + r.camera.id + "' (first on line " +
                              std::to_string(it->second) + ")");
      }
      out.push_back(std::move(r));
    }
    return out;
  }

 private:
  // A misspelt optional key would otherwise be dropped without a word.
  void CheckKnownKeys(const YAML::Node& map, const std::set<std::string>& known,
                      const std::string& where) const {
    for (const auto& kv : map) {
      const std::string key = kv.first.IsScalar() ? kv.first.Scalar() : std::string();
      if (known.count(key) == 0) Fail(kv.first, where + "unknown key '" + key + "'");
    }
  }

  std::vector<double> Numbers(const YAML::Node& node, const std::string& key, size_t count) const {
    if (!node.IsSequence() || node.size() != count) {
      Fail(node, "'" + key + "' must be a list of " + std::to_string(count) + " numbers" +
                     (node.IsSequence() ? " (found " + std::to_string(node.size()) + ")" : ""));
    }
    std::vector<double> out;
    for (size_t i = 0; i < count; ++i) {
      out.push_back(Number(node[i], key + "[" + std::to_string(i) + "]"));
    }
    return out;
  }

  CameraRecord ParseCamera(const YAML::Node& entry) {
    if (!entry.IsMap()) Fail(entry, "each camera must be a mapping");
    CheckDuplicateKeys(entry);
    CheckKnownKeys(entry, CameraKeys(), "");
    CameraRecord r;
    CameraSpec& cam = r.camera;
    cam.id = Scalar(Required(entry, "id"), "id");
    if (cam.id.empty()) Fail(entry["id"], "'id' is empty");
    set_context("camera '" + cam.id + "': ");

    const YAML::Node status = Required(entry, "status");
    const std::string status_text = Scalar(status, "status");
    if (status_text == "calibrated") {
      r.seen = true;
    } else if (status_text == "unseen") {
      r.seen = false;
    } else if (status_text == "intrinsics") {
      r.seen = false;
      r.intrinsics_only = true;
    } else {
      Fail(status,
           "'status' must be calibrated or unseen, or intrinsics, got '" + status_text + "'");
    }

    CameraIntrinsics& k = cam.intrinsics;
    const YAML::Node resolution = Required(entry, "resolution");
    if (!resolution.IsSequence() || resolution.size() != 2) {
      Fail(resolution, "'resolution' must be a list [width, height]");
    }
    k.width = static_cast<int>(Integer(resolution[0], "resolution width", 1, INT_MAX));
    k.height = static_cast<int>(Integer(resolution[1], "resolution height", 1, INT_MAX));

    const YAML::Node matrix = Required(entry, "camera_matrix");
    const std::vector<double> m = Numbers(matrix, "camera_matrix", 9);
    // The pinhole model of camera_model.h has no skew (K[0][1]) and K is
    // upper triangular with K[2][2] = 1; anything else is another model.
    if (m[1] != 0.0) Fail(matrix, "camera_matrix skew " + FormatDouble(m[1]) + " is not 0");
    if (m[3] != 0.0 || m[6] != 0.0 || m[7] != 0.0 || m[8] != 1.0) {
      Fail(matrix, "camera_matrix rows must be [fx, 0, cx], [0, fy, cy], [0, 0, 1]");
    }
    k.fx = m[0];
    k.cx = m[2];
    k.fy = m[4];
    k.cy = m[5];
    if (!(k.fx > 0.0) || !(k.fy > 0.0)) {
      Fail(matrix, "camera_matrix focal lengths fx " + FormatDouble(k.fx) + ", fy " +
                       FormatDouble(k.fy) + " must be > 0");
    }

    const std::vector<double> d = Numbers(Required(entry, "distortion"), "distortion", 5);
    for (size_t i = 0; i < 5; ++i) k.distortion[i] = d[i];

    // An unseen camera has no estimated pose; the writer still writes one,
    // but a hand-written file may leave it out.
    const YAML::Node pose = entry["T_map_camera"];
    if (r.seen || pose.IsDefined()) {
      cam.pose_map_camera = ParsePose(Required(entry, "T_map_camera"));
    }

    const YAML::Node covariance = entry["covariance"];
    if (covariance.IsDefined()) r.covariance = ParseCovariance(covariance);

    const YAML::Node detections = entry["detections"];
    if (detections.IsDefined()) {
      r.num_detections = static_cast<int>(Integer(detections, "detections", 0, INT_MAX));
    }
    const YAML::Node max_range = entry["max_range"];
    if (max_range.IsDefined()) {
      cam.max_detection_range_m = Number(max_range, "max_range");
      if (!(cam.max_detection_range_m > 0.0)) {
        Fail(max_range,
             "'max_range' " + FormatDouble(cam.max_detection_range_m) + " must be > 0 (m)");
      }
    }
    return r;
  }

  Pose3 ParsePose(const YAML::Node& node) const {
    if (!node.IsMap()) Fail(node, "'T_map_camera' must have 'position' and 'quaternion'");
    CheckDuplicateKeys(node);
    CheckKnownKeys(node, {"position", "quaternion"}, "T_map_camera: ");
    const std::vector<double> t = Numbers(Required(node, "position"), "position", 3);
    const YAML::Node qnode = Required(node, "quaternion");
    const std::vector<double> q = Numbers(qnode, "quaternion", 4);
    const Eigen::Quaterniond quat(q[3], q[0], q[1], q[2]);
    const double norm = quat.norm();
    if (!(std::abs(norm - 1.0) <= kQuaternionNormTolerance)) {
      Fail(qnode, "quaternion [qx, qy, qz, qw] has norm " + FormatShort(norm) +
                      ", expected 1 (tolerance " + FormatDouble(kQuaternionNormTolerance) + ")");
    }
    return MakePose3(Eigen::Vector3d(t[0], t[1], t[2]), quat);
  }

  Eigen::Matrix<double, 6, 6> ParseCovariance(const YAML::Node& node) const {
    const std::vector<double> v = Numbers(node, "covariance", 36);
    Eigen::Matrix<double, 6, 6> c;
    for (int r = 0; r < 6; ++r) {
      for (int k = 0; k < 6; ++k) c(r, k) = v[static_cast<size_t>(6 * r + k)];
    }
    const double scale = std::max(c.cwiseAbs().maxCoeff(), 1e-300);
    const double asymmetry = (c - c.transpose()).cwiseAbs().maxCoeff();
    if (asymmetry > kCovarianceSymmetryTolerance * scale) {
      Fail(node, "covariance is not symmetric (max |C - C^T| = " + FormatShort(asymmetry) + ")");
    }
    const Eigen::Matrix<double, 6, 6> sym = 0.5 * (c + c.transpose());
    const double min_eig =
        Eigen::SelfAdjointEigenSolver<Eigen::Matrix<double, 6, 6>>(sym, Eigen::EigenvaluesOnly)
            .eigenvalues()
            .minCoeff();
    if (min_eig < -kCovarianceEigenTolerance * scale) {
      Fail(node, "covariance is not positive semi-definite (smallest eigenvalue " +
                     FormatShort(min_eig) + ")");
    }
    return sym;
  }
};

// Numbers go out as FormatDouble strings: shortest exact text, so a file
// reads back to the same doubles (yaml-cpp's own double output rounds to
// its precision setting).
void EmitNumbers(YAML::Emitter* out, const double* v, size_t n, const std::string& path,
                 const std::string& what) {
  *out << YAML::Flow << YAML::BeginSeq;
  for (size_t i = 0; i < n; ++i) {
    if (!std::isfinite(v[i])) {
      throw InputError(path, 0, what + ": non-finite value " + FormatDouble(v[i]));
    }
    *out << FormatDouble(v[i]);
  }
  *out << YAML::EndSeq;
}

}  // namespace

std::vector<CameraRecord> ReadCamerasYaml(const std::string& path) { return Parser(path).Parse(); }

void WriteCamerasYaml(const std::vector<CameraRecord>& cameras, const std::string& path) {
  YAML::Emitter out;
  out << YAML::BeginMap << YAML::Key << "cameras" << YAML::Value;
  if (cameras.empty()) out << YAML::Flow;  // "cameras: []"
  out << YAML::BeginSeq;
  std::set<std::string> ids;
  for (const CameraRecord& r : cameras) {
    const CameraSpec& cam = r.camera;
    const CameraIntrinsics& k = cam.intrinsics;
    const std::string what = "camera '" + cam.id + "'";
    // Refuse what the reader would reject, so a written file always loads.
    if (cam.id.empty()) throw InputError(path, 0, "a camera has an empty id");
    if (!ids.insert(cam.id).second)
      throw InputError(path, 0, "duplicate camera id '" + cam.id + "'");
    if (!k.IsValid()) throw InputError(path, 0, what + ": invalid intrinsics");

    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << cam.id;
    const char* status = r.intrinsics_only ? "intrinsics" : (r.seen ? "calibrated" : "unseen");
    out << YAML::Key << "status" << YAML::Value << status;
    out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << k.width
        << k.height << YAML::EndSeq;
    const double m[9] = {k.fx, 0.0, k.cx, 0.0, k.fy, k.cy, 0.0, 0.0, 1.0};
    out << YAML::Key << "camera_matrix" << YAML::Value;
    EmitNumbers(&out, m, 9, path, what);
    out << YAML::Key << "distortion" << YAML::Value;
    EmitNumbers(&out, k.distortion.data(), 5, path, what);

    if (!r.intrinsics_only) {
      const std::array<double, 7> pose = TranslationQuaternionFields(cam.pose_map_camera);
      out << YAML::Key << "T_map_camera" << YAML::Value << YAML::BeginMap;
      out << YAML::Key << "position" << YAML::Value;
      EmitNumbers(&out, pose.data(), 3, path, what);
      out << YAML::Key << "quaternion" << YAML::Value;
      EmitNumbers(&out, pose.data() + 3, 4, path, what);
      out << YAML::EndMap;
    }

    if (r.covariance && !r.intrinsics_only) {
      double c[36];
      for (int i = 0; i < 6; ++i) {
        for (int j = 0; j < 6; ++j) c[6 * i + j] = (*r.covariance)(i, j);
      }
      out << YAML::Key << "covariance" << YAML::Value;
      EmitNumbers(&out, c, 36, path, what);
    }
    if (r.num_detections < 0) throw InputError(path, 0, what + ": negative detection count");
    if (!(cam.max_detection_range_m > 0.0) || !std::isfinite(cam.max_detection_range_m)) {
      throw InputError(path, 0, what + ": max_range must be a positive finite number");
    }
    out << YAML::Key << "detections" << YAML::Value << r.num_detections;
    out << YAML::Key << "max_range" << YAML::Value << FormatDouble(cam.max_detection_range_m);
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  WriteYamlFile(out, path);
}

}  // namespace sightline::io
