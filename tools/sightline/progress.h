// A one-line progress bar on stderr, drawn only when stderr is a terminal
// (DESIGN.md: long work shows progress on a TTY and stays quiet otherwise).
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_PROGRESS_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_PROGRESS_H_

#include <chrono>
#include <string>

namespace sightline::cli {

class ProgressBar {
 public:
  ProgressBar(std::string label, double total);
  ~ProgressBar();
  // 'done' in the units of 'total'; 'detail' is printed after the bar.
  void Update(double done, const std::string& detail = "");
  void Finish();
  bool enabled() const { return enabled_; }

 private:
  std::string label_;
  double total_;
  bool enabled_;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace sightline::cli

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_PROGRESS_H_
