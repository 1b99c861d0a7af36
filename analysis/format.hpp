#pragma once
// How numbers appear in tables and text. p-values never print as 0: below 1e-16 (beyond what
// double-precision tails resolve) they print as "< 1e-16".
#include <string>

namespace natlab::analysis {

std::string format_number(double x, int significant = 4);  // "%.4g"-like; NaN -> "NA"
std::string format_fixed(double x, int decimals);          // "%.2f"; NaN -> "NA"
std::string format_p(double p);  // tables: "0.000723", "2.1e-09", "< 1e-16"
std::string apa_p(double p);     // text: "p = .023", "p < .001"
std::string apa_unit(double x,
                     int decimals = 3);  // a value in [-1, 1] without leading zero: ".058"
std::string stars(double p);             // "***" p < .001, "**" p < .01, "*" p < .05, else ""

}  // namespace natlab::analysis
