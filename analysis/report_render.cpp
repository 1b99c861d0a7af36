// The report document as Markdown and as HTML (one page, no outside links).
#include <cctype>
#include <sstream>

#include "analysis/report.hpp"

namespace natlab::analysis {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) {
    switch (c) {
      case '&': o += "&amp;"; break;
      case '<': o += "&lt;"; break;
      case '>': o += "&gt;"; break;
      case '"': o += "&quot;"; break;
      default: o += c;
    }
  }
  return o;
}
// Escapes and turns *x* into <i>x</i>.
std::string html_inline(const std::string& s) {
  std::string e = html_escape(s), o;
  bool open = false;
  for (char c : e) {
    if (c == '*') {
      o += open ? "</i>" : "<i>";
      open = !open;
    } else {
      o += c;
    }
  }
  if (open) o += "</i>";
  return o;
}
std::string md_cell(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '|' ? std::string("\\|") : std::string(1, c);
  return o;
}

// In report text, *x* is italic; a '*' with no letter or digit on either side, or in a run of
// two or more, is a literal asterisk (significance marks).
bool literal_star(const std::string& t, std::size_t i) {
  auto alnum = [&](std::size_t j) { return std::isalnum(static_cast<unsigned char>(t[j])) != 0; };
  const bool prev_star = i > 0 && t[i - 1] == '*', next_star = i + 1 < t.size() && t[i + 1] == '*';
  if (prev_star || next_star) return true;
  return !(i > 0 && alnum(i - 1)) && !(i + 1 < t.size() && alnum(i + 1));
}

}  // namespace

std::string render_markdown(const std::vector<ReportBlock>& doc) {
  std::ostringstream o;
  bool first = true;
  for (const auto& b : doc) {
    switch (b.kind) {
      case ReportBlock::Kind::heading: o << (first ? "# " : "\n## ") << b.text << "\n\n"; break;
      case ReportBlock::Kind::paragraph: {
        std::string t;  // a lone "**" or "***" would turn bold: escape asterisks that stand alone
        for (std::size_t i = 0; i < b.text.size(); ++i) {
          bool run = b.text[i] == '*' && literal_star(b.text, i);
          t += run ? std::string("\\*") : std::string(1, b.text[i]);
        }
        o << t << "\n\n";
        break;
      }
      case ReportBlock::Kind::table: {
        const auto& t = b.table;
        o << "|";
        for (const auto& h : t.header) o << " " << md_cell(h) << " |";
        o << "\n|";
        for (std::size_t i = 0; i < t.header.size(); ++i)
          o << (i < t.align.size() && t.align[i] == 'r' ? "---:|" : ":---|");
        o << "\n";
        for (const auto& row : t.rows) {
          o << "|";
          for (const auto& c : row) {
            std::string e;
            for (char ch : md_cell(c)) e += ch == '*' ? std::string("\\*") : std::string(1, ch);
            o << " " << e << " |";
          }
          o << "\n";
        }
        o << "\n";
        break;
      }
      case ReportBlock::Kind::image: o << "![" << b.text << "](" << b.src << ")\n\n"; break;
    }
    first = false;
  }
  return o.str();
}

std::string render_html(const std::vector<ReportBlock>& doc) {
  std::ostringstream o;
  o << "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>natlab "
       "analysis</title>\n<style>\n"
       "body{font-family:'DejaVu Serif',Georgia,serif;max-width:52em;margin:2em auto;padding:0 "
       "1em;color:#000}\n"
       "table{border-collapse:collapse;margin:1em 0}th,td{padding:.25em .8em}\n"
       "thead th{border-top:2px solid #000;border-bottom:1px solid #000}tbody tr:last-child "
       "td{border-bottom:2px solid #000}\n"
       "td.r,th.r{text-align:right}td.l,th.l{text-align:left}img{max-width:100%}\n</style>\n</"
       "head>\n<body>\n";
  bool first = true;
  for (const auto& b : doc) {
    switch (b.kind) {
      case ReportBlock::Kind::heading:
        o << (first ? "<h1>" : "<h2>") << html_inline(b.text) << (first ? "</h1>\n" : "</h2>\n");
        break;
      case ReportBlock::Kind::paragraph: {
        // Keep runs of asterisks (significance marks) literal; single *x* pairs are italics.
        std::string t = b.text, marked;
        for (std::size_t i = 0; i < t.size(); ++i) {
          bool run = t[i] == '*' && literal_star(t, i);
          marked += run ? '\x01' : t[i];
        }
        std::string h = html_inline(marked);
        for (auto& c : h)
          if (c == '\x01') c = '*';
        o << "<p>" << h << "</p>\n";
        break;
      }
      case ReportBlock::Kind::table: {
        const auto& t = b.table;
        auto cls = [&](std::size_t i) {
          return i < t.align.size() && t.align[i] == 'r' ? "r" : "l";
        };
        o << "<table>\n<thead><tr>";
        for (std::size_t i = 0; i < t.header.size(); ++i)
          o << "<th class=\"" << cls(i) << "\">" << html_inline(t.header[i]) << "</th>";
        o << "</tr></thead>\n<tbody>\n";
        for (const auto& row : t.rows) {
          o << "<tr>";
          for (std::size_t i = 0; i < row.size(); ++i)
            o << "<td class=\"" << cls(i) << "\">" << html_escape(row[i]) << "</td>";
          o << "</tr>\n";
        }
        o << "</tbody>\n</table>\n";
        break;
      }
      case ReportBlock::Kind::image:
        o << "<figure><img src=\"" << html_escape(b.src) << "\" alt=\"" << html_escape(b.text)
          << "\"></figure>\n";
        break;
    }
    first = false;
  }
  o << "</body>\n</html>\n";
  return o.str();
}

}  // namespace natlab::analysis
