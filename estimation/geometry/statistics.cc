#include "estimation/geometry/statistics.h"

#include <algorithm>

namespace sightline {

double Median(std::vector<double> values) {
  if (values.empty()) return 0.0;
  const size_t n = values.size();
  auto upper = values.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(values.begin(), upper, values.end());
  if (n % 2 == 1) return *upper;
  const double lower = *std::max_element(values.begin(), upper);
  return 0.5 * (lower + *upper);
}

}  // namespace sightline
