#include "tools/sightline/report_common.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <sstream>

namespace sightline::cli::report {

namespace fs = std::filesystem;

namespace {

// The executable's directory (for files shipped next to the build tree).
fs::path ExecutableDir() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : exe.parent_path();
}

}  // namespace

std::string FindShipped(const std::string& explicit_path, const char* env, const std::string& base,
                        const std::string& relative) {
  if (!explicit_path.empty()) return explicit_path;
  std::vector<fs::path> candidates;
  if (const char* e = std::getenv(env); e != nullptr && *e != '\0')
    candidates.push_back(fs::path(e) / relative);
  candidates.push_back(fs::path(base) / relative);
  const fs::path exe = ExecutableDir();
  if (!exe.empty()) candidates.push_back(exe / ".." / ".." / base / relative);
  for (const fs::path& c : candidates) {
    if (fs::exists(c)) return fs::weakly_canonical(c).string();
  }
  return "";
}

std::string Fmt(double v, const char* format) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

std::string JoinCsv(const std::vector<std::string>& cells) {
  std::string line;
  for (size_t i = 0; i < cells.size(); ++i) line += (i > 0 ? "," : "") + cells[i];
  return line;
}

void WriteCsv(const Table& t, const std::string& path) {
  io::TextWriter w(path);
  w.WriteLine(JoinCsv(t.header));
  for (const auto& r : t.rows) w.WriteLine(JoinCsv(r));
  w.Commit();
}

Table ReadCsv(const std::string& path) {
  Table t;
  t.path = path;
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot read the file");
  std::string line;
  int number = 0;
  while (std::getline(in, line)) {
    ++number;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    if (number == 1) {
      t.header = cells;
      continue;
    }
    if (cells.size() != t.header.size()) {
      throw InputError(path, number,
                       std::to_string(cells.size()) + " fields, the header has " +
                           std::to_string(t.header.size()));
    }
    t.rows.push_back(std::move(cells));
  }
  if (t.header.empty()) throw InputError(path, 0, "empty file");
  return t;
}

Stat Summarize(const std::vector<double>& v) {
  Stat s;
  s.n = static_cast<int>(v.size());
  if (v.empty()) return s;
  s.mean = std::accumulate(v.begin(), v.end(), 0.0) / s.n;
  if (s.n > 1) {
    double ss = 0.0;
    for (double x : v) ss += (x - s.mean) * (x - s.mean);
    s.se = std::sqrt(ss / (s.n - 1) / s.n);
  }
  return s;
}

std::string PlusMinus(const Stat& s, const char* format) {
  return Fmt(s.mean, format) + " ± " + Fmt(s.se, format);
}

double SignTestP(int better, int n) {
  if (n <= 0) return 1.0;
  // C(n, k) / 2^n by logs (n is the number of seeds, but may be large).
  double p = 0.0;
  for (int k = std::max(0, better); k <= n; ++k) {
    p += std::exp(std::lgamma(n + 1.0) - std::lgamma(k + 1.0) - std::lgamma(n - k + 1.0) -
                  n * std::log(2.0));
  }
  return std::min(1.0, p);
}

double WilcoxonZ(const std::vector<double>& d) {
  std::vector<double> nz;
  for (double v : d) {
    if (v != 0.0) nz.push_back(v);
  }
  const size_t n = nz.size();
  if (n == 0) return 0.0;
  std::vector<size_t> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return std::abs(nz[a]) < std::abs(nz[b]); });
  double w = 0.0;
  for (size_t i = 0; i < n;) {
    size_t j = i;
    while (j + 1 < n && std::abs(nz[order[j + 1]]) == std::abs(nz[order[i]])) ++j;
    const double rank = 0.5 * static_cast<double>(i + j) + 1.0;  // mean of ranks i+1..j+1
    for (size_t k = i; k <= j; ++k) {
      if (nz[order[k]] < 0.0) w += rank;
    }
    i = j + 1;
  }
  const double m = static_cast<double>(n);
  return (w - m * (m + 1.0) / 4.0) / std::sqrt(m * (m + 1.0) * (2.0 * m + 1.0) / 24.0);
}

std::string MarkdownTable(const std::vector<std::string>& header,
                          const std::vector<std::vector<std::string>>& rows) {
  std::string md = "| " + header[0];
  for (size_t i = 1; i < header.size(); ++i) md += " | " + header[i];
  md += " |\n|";
  for (size_t i = 0; i < header.size(); ++i) md += i == 0 ? "---|" : "---:|";
  md += "\n";
  for (const auto& r : rows) {
    md += "| " + r[0];
    for (size_t i = 1; i < r.size(); ++i) md += " | " + r[i];
    md += " |\n";
  }
  return md;
}

// Runs the plotting script with $SIGHTLINE_PYTHON, else the first of
// python3 (on the PATH) and /usr/bin/python3 (Debian's, with
// python3-matplotlib) that has matplotlib; returns "" on success, else why
// the figures were not drawn.
std::string DrawFigures(const std::string& script, const std::string& script_name,
                        const std::string& dir, bool skip) {
  if (skip) return "skipped (--no-figures)";
  if (script.empty() || !fs::exists(script)) {
    return "skipped: the plotting script " + script_name + " was not found";
  }
  const auto quote = [](const std::string& s) {
    std::string q = "'";
    for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
    return q + "'";
  };
  std::vector<std::string> pythons;
  if (const char* p = std::getenv("SIGHTLINE_PYTHON"); p != nullptr && *p != '\0') {
    pythons.push_back(p);
  } else {
    pythons = {"python3", "/usr/bin/python3"};
  }
  std::string why;
  for (const std::string& python : pythons) {
    const std::string cmd = quote(python) + " " + quote(script) + " " + quote(dir) + " 2>&1";
    FILE* pipe = popen(cmd.c_str(), "r");
    if (pipe == nullptr) continue;
    std::string output;
    char buf[256];
    while (fgets(buf, sizeof(buf), pipe) != nullptr) output += buf;
    const int status = pclose(pipe);
    if (status == 0) return "";
    while (!output.empty() && output.back() == '\n') output.pop_back();
    why += (why.empty() ? "" : "; ") + python + ": " +
           (output.empty() ? "exit status " + std::to_string(status) : output);
  }
  return "skipped: python3 with matplotlib is needed (" + why + ")";
}

std::pair<int, int> ParseShard(const std::string& text) {
  const size_t slash = text.find('/');
  long long k = 0, n = 0;
  if (slash == std::string::npos || !io::ParseInt(text.substr(0, slash), &k) ||
      !io::ParseInt(text.substr(slash + 1), &n) || n < 1 || k < 1 || k > n) {
    throw UsageError("--shard: expected K/N with 1 <= K <= N, got '" + text + "'");
  }
  return {static_cast<int>(k), static_cast<int>(n)};
}

void WriteJson(const nlohmann::json& j, const std::string& path) {
  io::TextWriter w(path);
  w.Write(j.dump(2) + "\n");
  w.Commit();
}

}  // namespace sightline::cli::report
