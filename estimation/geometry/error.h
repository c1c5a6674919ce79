// The one error type for bad user data (STYLE.md, practice 5): a malformed
// log line, a NaN pose, an unknown id. It names the file and the line so the
// user can fix the input; programmer errors use assertions instead.
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_ERROR_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_ERROR_H_

#include <stdexcept>
#include <string>

namespace sightline {

class InputError : public std::runtime_error {
 public:
  // 'line' is 1-based; 0 means the problem concerns the whole file.
  InputError(std::string file, int line, std::string problem);
  explicit InputError(std::string problem);

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& problem() const { return problem_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string problem_;
};

// "file:line: problem", "file: problem" or "problem".
std::string FormatInputError(const std::string& file, int line, const std::string& problem);

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_ERROR_H_
