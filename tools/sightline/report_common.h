// Pieces shared by the `sightline report` suites (cmd_report.cc: meger2008;
// cmd_report_explore.cc: strategies, stachniss2005): CSV tables, means with
// standard errors, shipped-file lookup, shards and the matplotlib figures.
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_REPORT_COMMON_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_REPORT_COMMON_H_

#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "estimation/geometry/error.h"
#include "frontends/io/text_io.h"

namespace sightline::cli::report {

// A bad command line: printed by RunReport, exit 2.
struct UsageError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A shipped file: 'explicit_path' if given, else the first of
// $env/relative, ./base/relative, and <exe>/../../base/relative that exists.
std::string FindShipped(const std::string& explicit_path, const char* env, const std::string& base,
                        const std::string& relative);

// printf-style formatting of one number.
std::string Fmt(double v, const char* format);

// A CSV file with a header line; cells hold no commas.
struct Table {
  std::string path;  // where it was read from (for errors)
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;

  int Col(const std::string& name) const {
    const auto it = std::find(header.begin(), header.end(), name);
    if (it == header.end()) throw InputError(path, 1, "no column '" + name + "'");
    return static_cast<int>(it - header.begin());
  }
  const std::string& Str(size_t row, const std::string& name) const {
    return rows[row][static_cast<size_t>(Col(name))];
  }
  double Num(size_t row, const std::string& name) const {
    double v = 0.0;
    if (!io::ParseDouble(Str(row, name), &v) || !std::isfinite(v)) {
      throw InputError(path, static_cast<int>(row) + 2,
                       "column '" + name + "': not a finite number: '" + Str(row, name) + "'");
    }
    return v;
  }
};

std::string JoinCsv(const std::vector<std::string>& cells);
void WriteCsv(const Table& t, const std::string& path);
Table ReadCsv(const std::string& path);  // throws InputError naming file and line

struct Stat {
  int n = 0;
  double mean = 0.0;
  double se = 0.0;  // standard error of the mean
};

Stat Summarize(const std::vector<double>& v);
std::string PlusMinus(const Stat& s, const char* format);  // "mean ± se"

// Paired comparisons over seeds, distribution-free (Conover, Practical
// Nonparametric Statistics, 3rd ed., Sec. 3.4 and 5.7).
// The one-sided sign test: the probability of 'better' or more of 'n'
// untied pairs favouring one side if each were a fair coin,
// sum_{k >= better} C(n, k) / 2^n (1 for n = 0).
double SignTestP(int better, int n);
// The Wilcoxon signed-rank statistic's normal approximation for paired
// differences 'd' (zeros dropped, tied |d| given their mean rank): z =
// (W - n(n+1)/4) / sqrt(n(n+1)(2n+1)/24), W the rank sum of the negative
// differences, so z > 0 when the differences lean negative. 0 without
// nonzero differences.
double WilcoxonZ(const std::vector<double>& d);

std::string MarkdownTable(const std::vector<std::string>& header,
                          const std::vector<std::vector<std::string>>& rows);

// Runs the plotting 'script' (found by FindShipped; 'script_name' names it in
// the message) on 'dir' with $SIGHTLINE_PYTHON, else the first of python3 and
// /usr/bin/python3 that has matplotlib; returns "" on success, else why the
// figures were not drawn.
std::string DrawFigures(const std::string& script, const std::string& script_name,
                        const std::string& dir, bool skip);

// "K/N" with 1 <= K <= N; throws UsageError otherwise.
std::pair<int, int> ParseShard(const std::string& text);

void WriteJson(const nlohmann::json& j, const std::string& path);

}  // namespace sightline::cli::report

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_REPORT_COMMON_H_
