#pragma once
// The three categories of a naturalness stimulus set (SPEC §3), in the order messages name
// them; shared by the lab app's set check (stimulus_list.cpp) and the online export.
#include <algorithm>
#include <iterator>
#include <map>
#include <string>

namespace natlab::experiment {

inline constexpr const char* kCategories[] = {"Gen", "Orig", "Bln"};

inline bool is_category(const std::string& name) {
  return std::find(std::begin(kCategories), std::end(kCategories), name) != std::end(kCategories);
}

// "15 Gen, 15 Orig, 15 Bln" (0 for a category the map lacks).
inline std::string counts_text(const std::map<std::string, int>& counts) {
  std::string s;
  for (const char* c : kCategories) {
    auto it = counts.find(c);
    s += (s.empty() ? "" : ", ") + std::to_string(it == counts.end() ? 0 : it->second) + " " + c;
  }
  return s;
}

}  // namespace natlab::experiment
