#include "tests/support/test_support.h"

#include <unistd.h>

#include <atomic>
#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace sightline::testing {

namespace fs = std::filesystem;

std::string DataPath(const std::string& relative) {
  const char* env = std::getenv("SIGHTLINE_DATA_DIR");
  const fs::path base = env != nullptr ? fs::path(env) : fs::path("data");
  return (base / relative).string();
}

namespace {
struct ScratchRoot {
  fs::path path;
  ScratchRoot() {
    path = fs::temp_directory_path() / ("sightline_test_" + std::to_string(::getpid()));
    fs::create_directories(path);
  }
  ~ScratchRoot() {
    if (std::getenv("SIGHTLINE_KEEP_TEST_FILES") == nullptr) {
      std::error_code ec;
      fs::remove_all(path, ec);
    }
  }
};
ScratchRoot& Root() {
  static ScratchRoot root;
  return root;
}
}  // namespace

std::string ScratchDir() {
  static std::atomic<int> counter{0};
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  std::string name = info != nullptr ? std::string(info->test_suite_name()) + "." + info->name()
                                     : std::string("global");
  for (char& c : name)
    if (c == '/') c = '_';
  const fs::path dir = Root().path / (name + "_" + std::to_string(counter++));
  fs::create_directories(dir);
  return dir.string();
}

std::string WriteScratchFile(const std::string& name, const std::string& content) {
  static thread_local std::string dir;
  static thread_local std::string dir_test;
  const ::testing::TestInfo* info = ::testing::UnitTest::GetInstance()->current_test_info();
  const std::string test = info != nullptr ? info->name() : "";
  if (dir.empty() || dir_test != test) {
    dir = ScratchDir();
    dir_test = test;
  }
  const std::string path = (fs::path(dir) / name).string();
  std::ofstream out(path, std::ios::binary);
  out << content;
  return path;
}

::testing::AssertionResult Pose2Near(const Pose2& e, const Pose2& a, double tol_m, double tol_rad) {
  const double dxy = std::hypot(e.x - a.x, e.y - a.y);
  const double dyaw = std::abs(NormalizeAngle(e.yaw - a.yaw));
  if (dxy <= tol_m && dyaw <= tol_rad) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "expected " << e << ", got " << a << " (|dxy| " << dxy
                                       << " m, |dyaw| " << dyaw << " rad)";
}

::testing::AssertionResult Pose3Near(const Pose3& e, const Pose3& a, double tol_m, double tol_rad) {
  const double dt = (e.translation() - a.translation()).norm();
  const double dr = RotationAngleBetween(e.linear(), a.linear());
  if (dt <= tol_m && dr <= tol_rad) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "expected t=" << e.translation().transpose()
                                       << ", got t=" << a.translation().transpose() << " (|dt| "
                                       << dt << " m, rotation " << dr << " rad)";
}

::testing::AssertionResult ThrowsInputError(const std::function<void()>& fn,
                                            const std::vector<std::string>& fragments) {
  try {
    fn();
  } catch (const InputError& e) {
    const std::string msg = e.what();
    for (const std::string& f : fragments) {
      if (msg.find(f) == std::string::npos) {
        return ::testing::AssertionFailure()
               << "InputError '" << msg << "' does not contain '" << f << "'";
      }
    }
    return ::testing::AssertionSuccess() << msg;
  } catch (const std::exception& e) {
    return ::testing::AssertionFailure() << "threw a non-InputError: " << e.what();
  }
  return ::testing::AssertionFailure() << "did not throw";
}

}  // namespace sightline::testing
