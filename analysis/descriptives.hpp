#pragma once
// Descriptive statistics of one group of observations.
#include <map>
#include <string>
#include <vector>

namespace natlab::analysis {

struct Descriptives {
  std::string level;
  std::size_t n = 0;
  double mean = 0, sd = 0, se = 0, median = 0, min = 0, max = 0;  // sd with divisor n - 1
};

// Throws natlab::Error when x is empty. sd and se are NaN for n = 1.
Descriptives describe(const std::string& level, const std::vector<double>& x);

// How often each value occurs (the rating distribution of a Likert scale).
std::map<double, long> distribution(const std::vector<double>& x);

}  // namespace natlab::analysis
