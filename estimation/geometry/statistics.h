// Summary statistics of error lists, shared by the run summaries, the
// calibration report and the benchmarks so they all mean the same thing.
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_STATISTICS_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_STATISTICS_H_

#include <vector>

namespace sightline {

// The median (the mean of the two middle values for an even count); 0 when
// 'values' is empty. NaN values are the caller's to keep out.
double Median(std::vector<double> values);

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_STATISTICS_H_
