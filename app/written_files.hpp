#pragma once
// How a command names the files it wrote into its output folder, the first with its folder:
// "wrote report/results.json, descriptives.csv, figure.svg".
#include <filesystem>
#include <ostream>
#include <string>
#include <vector>

namespace natlab::cli {

inline void print_written(std::ostream& out, const std::vector<std::string>& files) {
  out << "wrote";
  for (std::size_t i = 0; i < files.size(); ++i)
    out << (i ? ", " : " ") << (i ? std::filesystem::path(files[i]).filename().string() : files[i]);
  out << "\n";
}

}  // namespace natlab::cli
