#include "r_reference.hpp"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <stdexcept>

#include "test_support.hpp"

namespace natlab::test {
namespace {

std::string trim(const std::string& s) {
  const auto a = s.find_first_not_of(" \t\r"), b = s.find_last_not_of(" \t\r");
  return a == std::string::npos ? std::string() : s.substr(a, b - a + 1);
}

// Splits at `sep` outside double quotes and braces.
std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out(1);
  bool quoted = false;
  int depth = 0;
  for (char c : s) {
    if (c == '"') quoted = !quoted;
    if (!quoted && c == '{') ++depth;
    if (!quoted && c == '}') --depth;
    if (c == sep && !quoted && depth == 0)
      out.emplace_back();
    else
      out.back() += c;
  }
  return out;
}

bool is_number(const std::string& s, double* v) {
  if (s == "NA" || s == "NaN") return *v = NAN, true;
  char* end = nullptr;
  *v = std::strtod(s.c_str(), &end);
  return !s.empty() && *end == '\0';
}

// One "KEY [WORD...] [:] VALUE" or "KEY [WORD...] [:] { ITEM, ... }" piece of a line.
RRecord parse_record(const std::string& piece, const std::string& where) {
  RRecord r;
  std::size_t i = 0;
  while (i < piece.size() &&
         (std::isalnum(static_cast<unsigned char>(piece[i])) || piece[i] == '_' || piece[i] == '.'))
    ++i;
  r.key = piece.substr(0, i);
  if (r.key.empty()) throw std::runtime_error(where + ": no key at '" + piece + "'");
  std::string rest = trim(piece.substr(i));
  const auto open = rest.find('{'), colon = rest.find(':');
  const auto head_end = std::min(open, colon);
  for (const auto& w : split(trim(rest.substr(0, head_end)), ' '))
    if (!trim(w).empty()) r.labels.push_back(trim(w));
  if (head_end == std::string::npos)
    throw std::runtime_error(where + ": " + r.key + ": no ':' or '{' after the key");
  rest = trim(rest.substr(head_end + (head_end == colon ? 1 : 0)));
  if (!rest.empty() && rest.front() == '{') {
    if (rest.back() != '}') throw std::runtime_error(where + ": " + r.key + ": no closing '}'");
    rest = rest.substr(1, rest.size() - 2);
  }
  for (const auto& raw : split(rest, ',')) {
    const std::string item = trim(raw);
    double v = 0;
    if (item.size() >= 2 && item.front() == '"' && item.back() == '"')
      r.labels.push_back(item.substr(1, item.size() - 2));
    else if (is_number(item, &v))
      r.values.push_back(v);
    else if (!item.empty() && item.find_first_of(" \"{}") == std::string::npos)
      r.labels.push_back(item);  // TRUE, FALSE
    else
      throw std::runtime_error(where + ": " + r.key + ": cannot read '" + item + "'");
  }
  return r;
}

}  // namespace

RReference RReference::read(const std::string& name) {
  RReference ref;
  ref.file = "tests/data/analysis/" + name;
  std::ifstream in(fixture("analysis/" + name));
  if (!in) throw std::runtime_error("cannot open the R reference file " + ref.file);
  std::string text;
  int line = 0;
  const std::string opener = "// ---- ";
  while (std::getline(in, text)) {
    ++line;
    const std::string where = ref.file + ":" + std::to_string(line);
    text = trim(text);
    if (text.rfind(opener, 0) == 0) {
      ref.blocks.emplace_back();
      ref.blocks.back().file = ref.file;
      ref.blocks.back().title = trim(text.substr(opener.size()));
      ref.blocks.back().line = line;
      continue;
    }
    if (text.empty() || text.rfind("//", 0) == 0) continue;
    if (ref.blocks.empty())
      throw std::runtime_error(where + ": a value before the first '" + opener + "' line");
    for (const auto& piece : split(text, ';')) {
      RRecord r = parse_record(trim(piece), where);
      r.line = line;
      ref.blocks.back().records.push_back(std::move(r));
    }
  }
  if (ref.blocks.empty()) throw std::runtime_error(ref.file + ": no '" + opener + "' block");
  return ref;
}

const RBlock& RReference::block(const std::string& title) const {
  std::string titles;
  for (const auto& b : blocks) {
    if (b.title == title) return b;
    titles += "\n  " + b.title;
  }
  throw std::runtime_error(file + ": no block '// ---- " + title + "'; there are:" + titles);
}

void RBlock::fail(int at, const std::string& what) const {
  throw std::runtime_error(file + ":" + std::to_string(at) + ": " + what);
}

const RRecord& RBlock::record(const std::string& key, std::size_t count) const {
  const RRecord* found = nullptr;
  for (const auto& r : records)
    if (r.key == key) {
      if (found) fail(r.line, key + ": more than one in the block '" + title + "'");
      found = &r;
    }
  if (!found) fail(line, "no '" + key + "' in the block '" + title + "'");
  if (found->values.size() != count)
    fail(found->line, key + ": " + std::to_string(found->values.size()) +
                          " numbers, the test expects " + std::to_string(count));
  return *found;
}

bool RBlock::flag(const std::string& key) const {
  const RRecord& r = record(key, 0);
  if (r.labels.size() == 1 && (r.labels[0] == "TRUE" || r.labels[0] == "FALSE"))
    return r.labels[0] == "TRUE";
  fail(r.line, key + ": not TRUE or FALSE");
}

std::vector<RRecord> RBlock::rows(const std::string& key, std::size_t labels,
                                  std::size_t count) const {
  std::vector<RRecord> out;
  for (const auto& r : records)
    if (r.key == key) {
      if (r.labels.size() != labels || r.values.size() != count)
        fail(r.line, key + ": " + std::to_string(r.labels.size()) + " labels and " +
                         std::to_string(r.values.size()) + " numbers, the test expects " +
                         std::to_string(labels) + " and " + std::to_string(count));
      out.push_back(r);
    }
  if (out.empty()) fail(line, "no '" + key + "' in the block '" + title + "'");
  return out;
}

RTable RTable::read(const std::string& name) {
  RTable t;
  t.file = "tests/data/analysis/" + name;
  std::ifstream in(fixture("analysis/" + name));
  if (!in) throw std::runtime_error("cannot open the R reference file " + t.file);
  auto fields = [](std::string text) {
    std::vector<std::string> f = split(trim(text), '\t');
    if (f.size() > 1 && trim(f.back()).empty()) f.pop_back();  // cat(..., sep = "\t", "\n")
    return f;
  };
  std::string text;
  if (!std::getline(in, text)) throw std::runtime_error(t.file + ": empty");
  t.columns = fields(text);
  for (int line = 2; std::getline(in, text); ++line) {
    if (trim(text).empty()) continue;
    const std::string where = t.file + ":" + std::to_string(line);
    const auto f = fields(text);
    if (f.size() != t.columns.size())
      throw std::runtime_error(where + ": " + std::to_string(f.size()) +
                               " fields, the header has " + std::to_string(t.columns.size()));
    std::vector<double> row;
    for (std::size_t i = 0; i < f.size(); ++i) {
      double v = 0;
      if (!is_number(trim(f[i]), &v))
        throw std::runtime_error(where + ": " + t.columns[i] + ": not a number: '" + f[i] + "'");
      row.push_back(v);
    }
    t.rows.push_back(std::move(row));
  }
  if (t.rows.empty()) throw std::runtime_error(t.file + ": no rows under the header");
  return t;
}

std::size_t RTable::column(const std::string& name) const {
  std::string names;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    if (columns[i] == name) return i;
    names += " " + columns[i];
  }
  throw std::runtime_error(file + ": no column '" + name + "'; there are:" + names);
}

}  // namespace natlab::test
