#include "analysis/ratings.hpp"

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <set>
#include <tuple>
#include <sstream>

#include <nlohmann/json.hpp>

#include "core/error.hpp"

namespace natlab::analysis {
namespace fs = std::filesystem;
namespace {

// Splits one line; CSV fields may be double-quoted ("" inside for a quote). Strips a final \r.
std::vector<std::string> split_line(std::string_view line, char sep) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  std::vector<std::string> out;
  std::string field;
  bool quoted = false;
  for (std::size_t i = 0; i < line.size(); ++i) {
    char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        field += '"';
        ++i;
      } else if (c == '"') {
        quoted = false;
      } else {
        field += c;
      }
    } else if (c == '"' && field.empty()) {
      quoted = true;
    } else if (c == sep) {
      out.push_back(std::move(field));
      field.clear();
    } else {
      field += c;
    }
  }
  out.push_back(std::move(field));
  for (auto& f : out) {
    auto b = f.find_first_not_of(" \t");
    auto e = f.find_last_not_of(" \t");
    f = b == std::string::npos ? std::string() : f.substr(b, e - b + 1);
  }
  return out;
}

bool is_missing(const std::string& s) { return s == "n/a" || s == "NA"; }

struct Columns {
  std::array<long, 4> index{-1, -1, -1, -1};  // participant, stimulus, group, rating
  long session = -1, repetition = -1;         // optional
  long source = -1;                           // optional: lab or online
  std::string missing;                        // names of the absent ones, "" when complete
  std::string duplicated;                     // a column name that occurs twice, "" when none
};

Columns find_columns(const std::vector<std::string>& header, const ReadOptions& options) {
  const std::array<std::string, 4> names{"participant", "stimulus", options.by, "rating"};
  Columns c;
  for (std::size_t i = 0; i < names.size(); ++i) {
    auto it = std::find(header.begin(), header.end(), names[i]);
    if (it == header.end()) {
      if (i == 2 && names[i] == "source")
        continue;  // grouping by source: a file without the column is its default source
      c.missing += (c.missing.empty() ? "'" : ", '") + names[i] + "'";
    } else {
      c.index[i] = it - header.begin();
    }
  }
  auto optional = [&](const char* name) {
    auto it = std::find(header.begin(), header.end(), name);
    return it == header.end() ? -1L : static_cast<long>(it - header.begin());
  };
  c.session = optional("session");
  c.repetition = optional("repetition");
  c.source = optional("source");
  std::set<std::string> seen;
  for (const auto& h : header)
    if (!h.empty() && !seen.insert(h).second && c.duplicated.empty()) c.duplicated = h;
  return c;
}

// FNV-1a: enough to notice the same file given twice under two names.
std::uint64_t content_hash(const std::string& text) {
  std::uint64_t h = 1469598103934665603ull;
  for (unsigned char ch : text) h = (h ^ ch) * 1099511628211ull;
  return h;
}

std::string first_line(const std::string& text) {
  auto nl = text.find('\n');
  std::string s = text.substr(0, nl);
  if (s.size() >= 3 && s.compare(0, 3, "\xEF\xBB\xBF") == 0) s.erase(0, 3);  // UTF-8 BOM
  return s;
}

char separator_for(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".csv" ? ',' : '\t';
}

std::string read_file(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  if (!in) throw Error("cannot open '" + p.string() + "'");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void append(RatingTable& to, RatingTable&& from) {
  to.rows.insert(to.rows.end(), std::make_move_iterator(from.rows.begin()),
                 std::make_move_iterator(from.rows.end()));
  to.files.insert(to.files.end(), from.files.begin(), from.files.end());
  to.missing += from.missing;
  to.out_of_scale += from.out_of_scale;
  to.bad_rows.insert(to.bad_rows.end(), from.bad_rows.begin(), from.bad_rows.end());
}

// Each (participant, session, stimulus, repetition) is rated once; a second row is a session run
// twice into one file or a file copied into another.
void check_unique_trials(const RatingTable& t) {
  std::map<std::tuple<std::string, std::string, std::string, std::string>, const Rating*> first;
  std::vector<std::string> dups;
  long count = 0;
  for (const auto& r : t.rows) {
    if (r.session.empty() || r.repetition.empty()) continue;
    auto [it, fresh] = first.try_emplace({r.participant, r.session, r.stimulus, r.repetition}, &r);
    if (fresh) continue;
    if (++count <= 5)
      dups.push_back(r.where + ": participant " + r.participant + ", session " + r.session +
                     ", stimulus " + r.stimulus + ", repetition " + r.repetition +
                     " is already rated at " + it->second->where);
  }
  if (dups.empty()) return;
  std::string msg =
      std::to_string(count) +
      " duplicated trial row(s) (the same participant, session, stimulus and repetition):";
  for (const auto& d : dups) msg += "\n  " + d;
  if (count > 5) msg += "\n  ... and " + std::to_string(count - 5) + " more";
  throw Error(msg);
}

// The value of a rating field: nullopt for a missing response ("n/a", "NA"; counted) or one off
// the scale left out with --exclude-out-of-scale (counted); throws "WHERE: ..." for one that is
// not a number or off the scale.
std::optional<double> rating_value(const std::string& r, const std::string& where,
                                   const ReadOptions& options, RatingTable& table) {
  if (is_missing(r)) {
    ++table.missing;
    return std::nullopt;
  }
  const std::string scale =
      std::to_string(options.scale_min) + "–" + std::to_string(options.scale_max);
  const char* begin = r.c_str();
  char* end = nullptr;
  errno = 0;
  double v = std::strtod(begin, &end);
  const bool decimal =
      r.find_first_not_of("0123456789+-.eE") == std::string::npos;  // strtod takes 0x3 and inf
  if (r.empty() || !decimal || end != begin + r.size() || errno == ERANGE || !std::isfinite(v))
    throw Error(where + ": rating '" + r + "' is not a number (use n/a for no response)");
  if (v != std::floor(v) || v < options.scale_min || v > options.scale_max) {
    if (options.exclude_out_of_scale) {
      ++table.out_of_scale;
      return std::nullopt;
    }
    throw Error(where + ": rating '" + r + "' is not a whole number on the " + scale +
                " scale (give the scale with --scale MIN,MAX, or leave such rows out with "
                "--exclude-out-of-scale)");
  }
  return v;
}

// ---- jsPsych data (the online study) ----

// The top-level JSON values of `text`, one after another (JATOS's result file concatenates the
// result data of every study run, each a JSON array).
std::vector<std::string_view> json_values(std::string_view text) {
  std::vector<std::string_view> out;
  std::size_t i = 0;
  while (true) {
    while (i < text.size() && std::isspace(static_cast<unsigned char>(text[i]))) ++i;
    if (i >= text.size()) break;
    const std::size_t begin = i;
    if (text[i] != '[' && text[i] != '{') {
      out.push_back(
          text.substr(begin));  // not an array or object: let the JSON parser say what is wrong
      break;
    }
    int depth = 0;
    bool in_string = false;
    for (; i < text.size(); ++i) {
      const char c = text[i];
      if (in_string) {
        if (c == '\\')
          ++i;
        else if (c == '"')
          in_string = false;
      } else if (c == '"') {
        in_string = true;
      } else if (c == '[' || c == '{') {
        ++depth;
      } else if (c == ']' || c == '}') {
        if (--depth == 0) break;
      }
    }
    out.push_back(text.substr(begin, i < text.size() ? i + 1 - begin : std::string_view::npos));
    if (i >= text.size()) break;
    ++i;
  }
  return out;
}

// jsPsych's CSV: RFC 4180 records (a quoted field may hold commas, quotes and line breaks).
std::vector<std::vector<std::string>> csv_records(const std::string& text) {
  std::vector<std::vector<std::string>> out;
  std::vector<std::string> record;
  std::string field;
  bool quoted = false, any = false;
  std::size_t i = text.size() >= 3 && text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;
  for (; i < text.size(); ++i) {
    const char c = text[i];
    if (quoted) {
      if (c == '"' && i + 1 < text.size() && text[i + 1] == '"')
        field += '"', ++i;
      else if (c == '"')
        quoted = false;
      else
        field += c;
    } else if (c == '"') {
      quoted = true;
      any = true;
    } else if (c == ',') {
      record.push_back(std::move(field));
      field.clear();
      any = true;
    } else if (c == '\n' || c == '\r') {
      if (c == '\r' && i + 1 < text.size() && text[i + 1] == '\n') ++i;
      if (any || !field.empty()) {
        record.push_back(std::move(field));
        out.push_back(std::move(record));
      }
      record.clear();
      field.clear();
      any = false;
    } else {
      field += c;
      any = true;
    }
  }
  if (any || !field.empty()) {
    record.push_back(std::move(field));
    out.push_back(std::move(record));
  }
  return out;
}

// A jsPsych value as the text a TSV would hold: numbers without a trailing .0, null as "n/a".
std::string jspsych_text(const nlohmann::json& v) {
  if (v.is_null()) return "n/a";
  if (v.is_string()) return v.get<std::string>();
  if (v.is_number_integer()) return std::to_string(v.get<long long>());
  if (v.is_number()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && std::abs(d) < 1e15)
      return std::to_string(static_cast<long long>(d));
  }
  return v.dump();
}

bool looks_like_jspsych_csv(const std::string& header_line) {
  const auto h = split_line(header_line, ',');
  return std::find(h.begin(), h.end(), "trial_type") != h.end() &&
         std::find(h.begin(), h.end(), "trial_index") != h.end();
}

}  // namespace

RatingTable parse_jspsych(const std::string& text, const std::string& name, bool json,
                          const ReadOptions& options) {
  RatingTable table;
  table.files.push_back(name);
  // One trial: field -> value (text); `where` names it in messages.
  auto take = [&](const std::map<std::string, std::string>& t, const std::string& where) {
    auto get = [&](const std::string& k) {
      auto it = t.find(k);
      return it == t.end() ? std::string() : it->second;
    };
    if (get("trial_type") != "natlab-rating") return;
    const std::string phase = get("phase");
    if (!phase.empty() && phase != "main" && phase != "n/a") return;
    Rating row;
    row.participant = get("participant");
    row.stimulus = get("stimulus");
    row.source = get("source").empty() || get("source") == "n/a" ? "online" : get("source");
    row.group = options.by == "source" && !t.count("source") ? row.source : get(options.by);
    row.session = get("session");
    row.repetition = get("repetition");
    row.where = where;
    if (row.participant.empty() || row.participant == "n/a" || row.stimulus.empty() ||
        row.group.empty() || row.group == "n/a")
      throw Error(where + ": a natlab-rating trial without participant, stimulus or " + options.by);
    const std::optional<double> v =
        rating_value(get("rating").empty() ? "n/a" : get("rating"), where, options, table);
    if (!v) return;
    row.value = *v;
    table.rows.push_back(std::move(row));
  };
  if (json) {
    long index = 0;
    for (std::string_view piece : json_values(text)) {
      nlohmann::json doc;
      try {
        doc = nlohmann::json::parse(piece);
      } catch (const nlohmann::json::exception& e) {
        throw Error(name + ": not jsPsych data (JSON: " + std::string(e.what()) + ")");
      }
      if (doc.is_object()) doc = nlohmann::json::array({doc});
      if (!doc.is_array()) throw Error(name + ": not jsPsych data (expected an array of trials)");
      for (const auto& trial : doc) {
        ++index;
        if (!trial.is_object())
          throw Error(name + ": trial " + std::to_string(index) + " is not an object");
        std::map<std::string, std::string> t;
        for (const auto& [k, v] : trial.items()) t[k] = jspsych_text(v);
        take(t, name + ": trial " + std::to_string(index));
      }
    }
  } else {
    const auto records = csv_records(text);
    if (records.empty()) throw error_at(name, 1, "empty file, expected a header line");
    const auto& header = records[0];
    long lineno = 1;
    for (std::size_t r = 1; r < records.size(); ++r) {
      ++lineno;
      const auto& f = records[r];
      if (f.size() != header.size()) {
        table.bad_rows.push_back(name + ": record " + std::to_string(r + 1) + ": " +
                                 std::to_string(f.size()) + " of " + std::to_string(header.size()) +
                                 " fields (left out)");
        continue;
      }
      std::map<std::string, std::string> t;
      for (std::size_t i = 0; i < header.size(); ++i) t[header[i]] = f[i].empty() ? "n/a" : f[i];
      take(t, name + ": record " + std::to_string(r + 1));
    }
  }
  return table;
}

RatingTable parse_ratings(const std::string& text, const std::string& name, char sep,
                          const ReadOptions& options) {
  RatingTable table;
  table.files.push_back(name);
  std::istringstream in(text);
  std::string line;
  if (!std::getline(in, line)) throw error_at(name, 1, "empty file, expected a header line");
  if (line.size() >= 3 && line.compare(0, 3, "\xEF\xBB\xBF") == 0) line.erase(0, 3);
  const auto header = split_line(line, sep);
  const Columns cols = find_columns(header, options);
  if (!cols.missing.empty()) throw error_at(name, 1, "missing column " + cols.missing);
  if (!cols.duplicated.empty())
    throw error_at(name, 1, "column '" + cols.duplicated + "' appears twice in the header");
  long lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const auto f = split_line(line, sep);
    if (f.size() != header.size()) {
      table.bad_rows.push_back(
          name + ":" + std::to_string(lineno) + ": " + std::to_string(f.size()) + " of " +
          std::to_string(header.size()) + " fields (" +
          (f.size() < header.size() ? "an incomplete row"
                                    : "a row with more fields than the header") +
          ", left out)");
      continue;
    }
    const std::string where = name + ":" + std::to_string(lineno);
    const std::optional<double> v = rating_value(f[cols.index[3]], where, options, table);
    if (!v) continue;
    Rating row{f[cols.index[0]],
               f[cols.index[1]],
               cols.index[2] >= 0 ? f[cols.index[2]] : "",
               *v,
               "",
               "",
               ""};
    if (cols.session >= 0) row.session = f[cols.session];
    if (cols.repetition >= 0) row.repetition = f[cols.repetition];
    if (cols.source >= 0 && !f[cols.source].empty()) row.source = f[cols.source];
    if (cols.index[2] < 0) row.group = row.source;
    row.where = where;
    if (row.participant.empty() || row.group.empty() || row.stimulus.empty())
      throw error_at(name, lineno, "empty participant, stimulus or " + options.by);
    table.rows.push_back(std::move(row));
  }
  return table;
}

RatingTable read_ratings(const std::vector<std::string>& paths, const ReadOptions& options) {
  if (paths.empty()) throw Error("no input files");
  RatingTable table;
  std::map<fs::path, std::string> seen;           // canonical path -> as named
  std::map<std::uint64_t, std::string> contents;  // hash of the contents -> file
  auto take = [&](const fs::path& p, bool from_scan) {
    std::error_code ec;
    fs::path canonical = fs::weakly_canonical(p, ec);
    auto [at, fresh] = seen.try_emplace(ec ? p : canonical, p.string());
    if (!fresh)
      throw Error("'" + p.string() + "' is given twice (also as '" + at->second +
                  "'): its ratings would count twice");
    std::string text = read_file(p);
    const char sep = separator_for(p);
    // jsPsych data (the online study): JSON, JATOS's .txt result file, or jsPsych's CSV.
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(),
                   [](unsigned char c) { return std::tolower(c); });
    const bool json = ext == ".json" || ext == ".txt";
    if (json || (sep == ',' && looks_like_jspsych_csv(first_line(text)))) {
      if (from_scan && json) {
        // A folder's JSON that is not a jsPsych array (the study app's session and sidecar files) is passed over.
        const auto start = text.find_first_not_of(" \t\r\n");
        if (start == std::string::npos || text[start] != '[') return;
      }
      auto [same, unique] = contents.try_emplace(content_hash(text), p.string());
      if (!unique && read_file(same->second) == text)
        throw Error("'" + p.string() + "' has the same contents as '" + same->second +
                    "': its ratings would count twice");
      RatingTable t = parse_jspsych(text, p.string(), json, options);
      if (t.rows.empty() && t.missing == 0 && t.out_of_scale == 0 && from_scan) {
        table.skipped.push_back(
            {p.string(), "no natlab-rating trials (not data of natlab's online study)"});
        return;
      }
      append(table, std::move(t));
      return;
    }
    if (from_scan) {
      const Columns cols = find_columns(split_line(first_line(text), sep), options);
      if (!cols.missing.empty()) {
        table.skipped.push_back({p.string(), "no column " + cols.missing});
        return;
      }
    }
    auto [same, unique] = contents.try_emplace(content_hash(text), p.string());
    if (!unique && read_file(same->second) == text)
      throw Error("'" + p.string() + "' has the same contents as '" + same->second +
                  "': its ratings would count twice");
    append(table, parse_ratings(text, p.string(), sep, options));
  };
  for (const auto& arg : paths) {
    const fs::path p(arg);
    std::error_code ec;
    if (fs::is_directory(p, ec)) {
      std::vector<fs::path> found;
      for (const auto& e :
           fs::recursive_directory_iterator(p, fs::directory_options::follow_directory_symlink)) {
        if (!e.is_regular_file()) continue;
        std::string fname = e.path().filename().string();
        std::string ext = e.path().extension().string();
        std::transform(ext.begin(), ext.end(), ext.begin(),
                       [](unsigned char c) { return std::tolower(c); });
        if (ext != ".tsv" && ext != ".csv" && ext != ".json" && ext != ".txt") continue;
        if (fname.size() >= 11 && fname.compare(fname.size() - 11, 11, "_events.tsv") == 0)
          continue;
        found.push_back(e.path());
      }
      std::sort(found.begin(), found.end());
      for (const auto& f : found) take(f, true);
    } else if (fs::exists(p, ec)) {
      if (!fs::is_regular_file(p, ec))
        throw Error("cannot read '" + arg + "': not a regular file (a fifo or a device?)");
      take(p, false);
    } else {
      throw Error("cannot open '" + arg + "': no such file or folder");
    }
  }
  if (table.rows.empty()) {
    std::string named;
    for (const auto& p : paths) named += (named.empty() ? "" : ", ") + p;
    throw Error("no ratings found in " + named +
                (table.files.empty()
                     ? " (no .tsv or .csv file with the columns participant, stimulus, " +
                           options.by + ", rating)"
                     : ""));
  }
  check_unique_trials(table);
  return table;
}

}  // namespace natlab::analysis
