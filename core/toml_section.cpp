#include "core/toml_section.hpp"

#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>

#include "core/field_check.hpp"
#include "core/output_file.hpp"

namespace natlab {

struct TomlFile::Impl {
  std::string file;
  toml::table root;
  std::map<std::string, long> lines;  // every key at every depth, dotted
};

namespace {

long line_of(const toml::node& n) { return static_cast<long>(n.source().begin.line); }

void collect_lines(const toml::table& t, const std::string& prefix,
                   std::map<std::string, long>& lines) {
  for (const auto& [key, node] : t) {
    const std::string full =
        prefix.empty() ? std::string(key.str()) : prefix + "." + std::string(key.str());
    lines[full] = line_of(node);
    if (const toml::table* sub = node.as_table()) collect_lines(*sub, full, lines);
  }
}

const toml::table& as_table(const void* t) { return *static_cast<const toml::table*>(t); }
const toml::node* as_node(const void* n) { return static_cast<const toml::node*>(n); }

// Edits between two names, a swap of neighbours counting as one ("sclae" → "scale").
std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i)
    for (std::size_t j = 1; j <= b.size(); ++j) {
      d[i][j] = std::min(
          {d[i - 1][j] + 1, d[i][j - 1] + 1, d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1)});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1])
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
    }
  return d[a.size()][b.size()];
}

std::string number_text(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

std::string range_text(double lo, double hi, bool open_lo) {
  return std::string(open_lo ? "(" : "[") + number_text(lo) + ", " + number_text(hi) + "]";
}

}  // namespace

void require_in_range(const std::string& field, long value, long lo, long hi) {
  if (value < lo || value > hi)
    throw FieldError(field, "must be " + std::to_string(lo) + ".." + std::to_string(hi) + ", not " +
                                std::to_string(value));
}

void require_in_range(const std::string& field, double value, double lo, double hi, bool open_lo) {
  if (!((open_lo ? value > lo : value >= lo) && value <= hi))
    throw FieldError(field,
                     "must be in " + range_text(lo, hi, open_lo) + ", not " + number_text(value));
}

std::string nearest_name(const std::string& name, const std::set<std::string>& known) {
  std::string best;
  std::size_t best_distance = std::max<std::size_t>(1, name.size() / 3) + 1;
  for (const auto& k : known) {
    const std::size_t d = edit_distance(name, k);
    if (d < best_distance) best = k, best_distance = d;
  }
  if (best.empty() && name.size() >= 3)  // a shortened key: "blend" for "blend_frames"
    for (const auto& k : known)
      if (k.rfind(name, 0) == 0) return k;
  return best;
}

// ---------------------------------------------------------------- TomlFile

TomlFile::TomlFile(const std::string& text, const std::string& file) {
  auto impl = std::make_shared<Impl>();
  impl->file = file;
  try {
    impl->root = toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw error_at(file, static_cast<long>(e.source().begin.line), std::string(e.description()));
  }
  collect_lines(impl->root, "", impl->lines);
  impl_ = std::move(impl);
}

TomlFile TomlFile::read(const std::string& path, const std::string& what) {
  return TomlFile(output::read_text_file(path, what + " " + path), path);
}

TomlSection TomlFile::root() const { return TomlSection(impl_, &impl_->root, ""); }
const std::string& TomlFile::file() const { return impl_->file; }

long TomlFile::line(const std::string& dotted_key) const {
  auto it = impl_->lines.find(dotted_key);
  return it == impl_->lines.end() ? 0 : it->second;
}

const std::map<std::string, long>& TomlFile::lines() const { return impl_->lines; }

std::string TomlFile::where(const std::string& dotted_key) const {
  const long l = line(dotted_key);
  return impl_->file + (l ? ":" + std::to_string(l) : std::string()) + ": " + dotted_key + ": ";
}

// ---------------------------------------------------------------- TomlSection

TomlSection::TomlSection(std::shared_ptr<const TomlFile::Impl> file, const void* table,
                         std::string prefix)
    : file_(std::move(file)), table_(table), prefix_(std::move(prefix)) {}

const std::string& TomlSection::file() const { return file_->file; }

std::string TomlSection::full(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

Error TomlSection::error(const std::string& key, const std::string& message) const {
  auto it = file_->lines.find(full(key));
  if (it == file_->lines.end()) return Error(file_->file + ": " + full(key) + ": " + message);
  return error_at(file_->file, it->second, full(key) + ": " + message);
}

Error TomlSection::field_error(const FieldError& e) const { return error(e.field(), e.message()); }

const void* TomlSection::node(const std::string& key) {
  known_.insert(key);
  return as_table(table_).get(key);
}

bool TomlSection::integer(const std::string& key, int& out) {
  return integer(key, out, std::numeric_limits<int>::min(), std::numeric_limits<int>::max());
}

bool TomlSection::integer(const std::string& key, int& out, long lo, long hi) {
  const toml::node* n = as_node(node(key));
  if (!n) return false;
  auto v = n->value_exact<std::int64_t>();
  if (!n->is_integer() || !v) throw error(key, "expected an integer");
  if (*v < lo || *v > hi)
    throw error(key, "must be " + std::to_string(lo) + ".." + std::to_string(hi) + ", not " +
                         std::to_string(*v));
  out = static_cast<int>(*v);
  return true;
}

bool TomlSection::seed(const std::string& key, std::uint64_t& out) {
  const toml::node* n = as_node(node(key));
  if (!n) return false;
  if (!n->is_integer()) throw error(key, "expected an integer");
  const std::int64_t v = *n->value_exact<std::int64_t>();
  if (v < 0) throw error(key, "must not be negative");
  out = static_cast<std::uint64_t>(v);
  return true;
}

bool TomlSection::number(const std::string& key, double& out) {
  const toml::node* n = as_node(node(key));
  if (!n) return false;
  if (!n->is_number()) throw error(key, "expected a number");
  const double v = n->is_integer() ? static_cast<double>(*n->value_exact<std::int64_t>())
                                   : *n->value_exact<double>();
  if (!std::isfinite(v))
    throw error(key, "must be a finite number, not " + std::string(std::isnan(v) ? "nan"
                                                                   : v > 0       ? "inf"
                                                                                 : "-inf"));
  out = v;
  return true;
}

bool TomlSection::number(const std::string& key, double& out, double lo, double hi, bool open_lo) {
  double v = out;
  if (!number(key, v)) return false;
  if ((open_lo ? v <= lo : v < lo) || v > hi)
    throw error(key, "must be in " + range_text(lo, hi, open_lo) + ", not " + number_text(v));
  out = v;
  return true;
}

bool TomlSection::boolean(const std::string& key, bool& out) {
  const toml::node* n = as_node(node(key));
  if (!n) return false;
  if (!n->is_boolean()) throw error(key, "expected true or false");
  out = *n->value_exact<bool>();
  return true;
}

bool TomlSection::string(const std::string& key, std::string& out) {
  const toml::node* n = as_node(node(key));
  if (!n) return false;
  if (!n->is_string()) throw error(key, "expected a string");
  out = *n->value_exact<std::string>();
  return true;
}

bool TomlSection::choice(const std::string& key, std::string& out,
                         const std::vector<std::string>& allowed) {
  std::string v = out;
  if (!string(key, v)) return false;
  if (std::find(allowed.begin(), allowed.end(), v) == allowed.end()) {
    std::string list;
    for (const auto& a : allowed) list += (list.empty() ? "" : ", ") + a;
    throw error(key, "must be one of " + list + ", not '" + v + "'");
  }
  out = v;
  return true;
}

bool TomlSection::strings(const std::string& key, std::vector<std::string>& out) {
  const toml::node* n = as_node(node(key));
  if (!n) return false;
  const toml::array* a = n->as_array();
  if (!a) throw error(key, "expected an array of strings");
  std::vector<std::string> values;
  for (const auto& e : *a) {
    if (!e.is_string())
      throw error_at(file_->file, line_of(e), full(key) + ": expected an array of strings");
    values.push_back(*e.value_exact<std::string>());
  }
  out = std::move(values);
  return true;
}

std::optional<TomlSection> TomlSection::table(const std::string& key) {
  const toml::node* n = as_node(node(key));
  if (!n) return std::nullopt;
  if (!n->is_table()) throw error(key, "expected a table [" + full(key) + "]");
  return TomlSection(file_, n->as_table(), full(key));
}

TomlSection::Kind TomlSection::kind(const std::string& key) {
  const toml::node* n = as_node(node(key));
  if (!n) return Kind::absent;
  if (n->is_boolean()) return Kind::boolean;
  if (n->is_table()) return Kind::table;
  return Kind::other;
}

std::vector<std::string> TomlSection::keys() const {
  std::vector<std::string> out;
  for (const auto& [key, node] : as_table(table_)) out.emplace_back(key.str());
  return out;
}

void TomlSection::skip(const std::string& key) { known_.insert(key); }

void TomlSection::finish() const {
  for (const auto& [k, v] : as_table(table_)) {
    const std::string key(k.str());
    if (known_.count(key)) continue;
    std::string hint;
    if (std::string near = nearest_name(key, known_); !near.empty()) {
      hint = " (did you mean '" + near + "'?)";
    } else if (!known_.empty()) {
      std::string list;
      for (const auto& n : known_) list += (list.empty() ? "" : ", ") + n;
      hint = " (known: " + list + ")";
    }
    throw error_at(file_->file, line_of(v), full(key) + ": unknown key" + hint);
  }
}

}  // namespace natlab
