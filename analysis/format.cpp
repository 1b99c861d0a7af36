#include "analysis/format.hpp"

#include <cmath>
#include <cstdio>

namespace natlab::analysis {

std::string format_number(double x, int significant) {
  if (std::isnan(x)) return "NA";
  if (std::isinf(x)) return x > 0 ? "Inf" : "-Inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", significant, x);
  return buf;
}

std::string format_fixed(double x, int decimals) {
  if (std::isnan(x)) return "NA";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, x);
  std::string s = buf;
  if (s.size() > 1 && s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos)
    s.erase(0, 1);  // "-0.00"
  return s;
}

std::string format_p(double p) {
  if (std::isnan(p)) return "NA";
  if (p < 1e-16) return "< 1e-16";
  char buf[64];
  if (p < 1e-4) {
    std::snprintf(buf, sizeof buf, "%.2g", p);
  } else {
    std::snprintf(buf, sizeof buf, "%.3g", p);
  }
  return buf;
}

std::string apa_unit(double x, int decimals) {
  std::string s = format_fixed(x, decimals);
  if (s.rfind("0.", 0) == 0)
    s.erase(0, 1);
  else if (s.rfind("-0.", 0) == 0)
    s.erase(1, 1);
  return s;
}

std::string apa_p(double p) {
  if (std::isnan(p)) return "p = NA";
  if (p < 0.001) return "p < .001";
  if (p >= 0.9995) return "p > .999";
  return "p = " + apa_unit(p, 3);
}

std::string stars(double p) {
  if (!(p < 0.05)) return "";
  if (p < 0.001) return "***";
  if (p < 0.01) return "**";
  return "*";
}

}  // namespace natlab::analysis
