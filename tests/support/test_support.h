// Shared test helpers: data paths, scratch directories, pose matchers and an
// InputError matcher (cartographer's rigid_transform_test_helpers.h style).
#ifndef SIGHTLINE_TESTS_SUPPORT_TEST_SUPPORT_H_
#define SIGHTLINE_TESTS_SUPPORT_TEST_SUPPORT_H_

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "estimation/geometry/error.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"

namespace sightline::testing {

// Path of a file under the project's data/ folder.
std::string DataPath(const std::string& relative);
// A fresh, empty directory for this test (removed at exit unless
// SIGHTLINE_KEEP_TEST_FILES is set).
std::string ScratchDir();
// Writes 'content' to 'name' inside ScratchDir() and returns its path.
std::string WriteScratchFile(const std::string& name, const std::string& content);

::testing::AssertionResult Pose2Near(const Pose2& expected, const Pose2& actual, double tol_m,
                                     double tol_rad);
::testing::AssertionResult Pose3Near(const Pose3& expected, const Pose3& actual, double tol_m,
                                     double tol_rad);

// Runs 'fn' and checks it throws an InputError whose message contains every
// one of 'fragments' (e.g. the file name, ":3:" and the problem).
::testing::AssertionResult ThrowsInputError(const std::function<void()>& fn,
                                            const std::vector<std::string>& fragments);

}  // namespace sightline::testing

#endif  // SIGHTLINE_TESTS_SUPPORT_TEST_SUPPORT_H_
