#include "estimation/geometry/error.h"

#include <utility>

namespace sightline {

std::string FormatInputError(const std::string& file, int line, const std::string& problem) {
  if (file.empty()) return problem;
  if (line <= 0) return file + ": " + problem;
  return file + ":" + std::to_string(line) + ": " + problem;
}

InputError::InputError(std::string file, int line, std::string problem)
    : std::runtime_error(FormatInputError(file, line, problem)),
      file_(std::move(file)),
      line_(line),
      problem_(std::move(problem)) {}

InputError::InputError(std::string problem)
    : std::runtime_error(problem), problem_(std::move(problem)) {}

}  // namespace sightline
