// Reading the project's numeric CSV files (trajectory.csv and the like): a header line of names,
// then rows of numbers ("nan" and "inf" read as such). Errors name the file and the line.
#pragma once

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace teleop::csv {

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;  ///< each as wide as the header

  /// The index of column `name`; throws naming the columns there are.
  std::size_t column(const std::string& name) const {
    for (std::size_t k = 0; k < header.size(); ++k)
      if (header[k] == name) return k;
    std::string have;
    for (const std::string& h : header) have += (have.empty() ? "" : ", ") + h;
    throw std::runtime_error("no column '" + name + "' (the columns: " + have + ")");
  }
};

inline std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream s(line);
  for (std::string cell; std::getline(s, cell, ',');) cells.push_back(cell);
  if (!line.empty() && line.back() == ',') cells.emplace_back();
  return cells;
}

inline Table read(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  Table t;
  std::string line;
  if (!std::getline(in, line)) throw std::runtime_error(path + ": empty, expected a header line");
  t.header = split(line);
  for (std::size_t line_no = 2; std::getline(in, line); ++line_no) {
    if (line.empty()) continue;
    const std::vector<std::string> cells = split(line);
    if (cells.size() != t.header.size())
      throw std::runtime_error(path + ":" + std::to_string(line_no) + ": " +
                               std::to_string(cells.size()) + " fields, the header has " +
                               std::to_string(t.header.size()));
    std::vector<double> row;
    row.reserve(cells.size());
    for (const std::string& c : cells) {
      char* end = nullptr;
      const double v = std::strtod(c.c_str(), &end);
      if (c.empty() || *end != '\0')
        throw std::runtime_error(path + ":" + std::to_string(line_no) + ": '" + c +
                                 "' is not a number");
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
  }
  return t;
}

}  // namespace teleop::csv
