// Reading what `sightline report` writes, for the report tests: whole files
// and CSV tables (header + rows by column name; cells never hold commas).
#ifndef SIGHTLINE_TESTS_SUPPORT_REPORT_FILES_H_
#define SIGHTLINE_TESTS_SUPPORT_REPORT_FILES_H_

#include <gtest/gtest.h>

#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

namespace sightline::testing {

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct Csv {
  std::vector<std::string> header;
  std::vector<std::map<std::string, std::string>> rows;
  // The cell as a number; a test failure when it is not one entirely.
  double Num(size_t row, const std::string& column) const {
    const std::string& s = rows[row].at(column);
    size_t used = 0;
    const double v = std::stod(s, &used);
    EXPECT_EQ(used, s.size()) << column << " '" << s << "'";
    return v;
  }
};

// A test failure for a missing file or a row whose length is not the header's.
inline Csv ReadCsv(const std::string& path) {
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << path;
  Csv csv;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string c; std::getline(ss, c, ',');) cells.push_back(c);
    if (!line.empty() && line.back() == ',') cells.push_back("");
    if (csv.header.empty()) {
      csv.header = cells;
      continue;
    }
    EXPECT_EQ(cells.size(), csv.header.size()) << path << ": " << line;
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < cells.size() && i < csv.header.size(); ++i)
      row[csv.header[i]] = cells[i];
    csv.rows.push_back(row);
  }
  return csv;
}

}  // namespace sightline::testing

#endif  // SIGHTLINE_TESTS_SUPPORT_REPORT_FILES_H_
