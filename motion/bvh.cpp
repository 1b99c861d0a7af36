#include "motion/bvh.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "core/error.hpp"

namespace natlab {
namespace {

// Bounds that keep a hostile file from exhausting memory before it is rejected.
constexpr int kMaxJoints = 10000;
constexpr long kMaxValues = 400'000'000;
// The largest magnitude a value may have: 1e6 (10 km in cm, or 2778 turns in degrees) is far
// beyond any real capture, while 1e308 would turn every later sum into inf and NaN.
constexpr double kMaxMagnitude = 1e6;

std::string format_value(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

const char* channel_name(BvhChannel c) {
  switch (c) {
    case BvhChannel::Xposition: return "Xposition";
    case BvhChannel::Yposition: return "Yposition";
    case BvhChannel::Zposition: return "Zposition";
    case BvhChannel::Xrotation: return "Xrotation";
    case BvhChannel::Yrotation: return "Yrotation";
    case BvhChannel::Zrotation: return "Zrotation";
  }
  return "?";
}

struct Token {
  std::string_view text;
  long line = 0;
};

// Whitespace tokenizer over the HIERARCHY part; tracks line numbers for messages.
class Lexer {
 public:
  Lexer(std::string_view text, const std::string& source) : text_(text), source_(source) {}

  bool at_end() {
    skip_space();
    return pos_ >= text_.size();
  }
  Token next(const char* expected_what) {
    skip_space();
    if (pos_ >= text_.size())
      throw error_at(source_, line_,
                     std::string("unexpected end of file, expected ") + expected_what);
    std::size_t start = pos_;
    while (pos_ < text_.size() && !is_space(text_[pos_])) ++pos_;
    return {text_.substr(start, pos_ - start), line_};
  }
  Token expect(std::string_view word) {
    Token t = next(std::string(word).c_str());
    if (t.text != word)
      throw error_at(source_, t.line,
                     "expected '" + std::string(word) + "', found '" + std::string(t.text) + "'");
    return t;
  }
  double number(const char* what) {
    Token t = next(what);
    return parse_number(t, what);
  }
  // A number of at most kMaxMagnitude; `what` and `owner` name it in the message.
  double bounded_number(const char* what, const std::string& owner) {
    Token t = next(what);
    double v = parse_number(t, what);
    if (std::fabs(v) > kMaxMagnitude)
      throw error_at(source_, t.line,
                     std::string(what) + " of joint '" + owner + "' is " + format_value(v) +
                         ", out of range (|value| > 1e6)");
    return v;
  }
  double parse_number(const Token& t, const char* what) const;
  long line() const { return line_; }
  std::size_t pos() const { return pos_; }
  // Moves to the start of the next line (after the current one ends).
  void skip_to_next_line() {
    while (pos_ < text_.size() && text_[pos_] != '\n') ++pos_;
    if (pos_ < text_.size()) {
      ++pos_;
      ++line_;
    }
  }
  const std::string& source() const { return source_; }

 private:
  static bool is_space(char c) {
    return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\f' || c == '\v';
  }
  void skip_space() {
    while (pos_ < text_.size() && is_space(text_[pos_])) {
      if (text_[pos_] == '\n') ++line_;
      ++pos_;
    }
  }
  std::string_view text_;
  const std::string& source_;
  std::size_t pos_ = 0;
  long line_ = 1;
};

// Parses a finite decimal number (exponents, leading '+' or '.', allowed) or returns false.
bool to_double(std::string_view s, double& out) {
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  if (s.empty()) return false;
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(out);
}

double Lexer::parse_number(const Token& t, const char* what) const {
  double v;
  if (!to_double(t.text, v))
    throw error_at(source_, t.line,
                   std::string("expected ") + what + ", found '" + std::string(t.text) + "'");
  return v;
}

bool parse_channel(std::string_view name, BvhChannel& out) {
  static const std::pair<const char*, BvhChannel> names[] = {
      {"xposition", BvhChannel::Xposition}, {"yposition", BvhChannel::Yposition},
      {"zposition", BvhChannel::Zposition}, {"xrotation", BvhChannel::Xrotation},
      {"yrotation", BvhChannel::Yrotation}, {"zrotation", BvhChannel::Zrotation}};
  std::string lower(name);
  for (auto& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  for (const auto& [n, ch] : names)
    if (lower == n) {
      out = ch;
      return true;
    }
  return false;
}

class HierarchyParser {
 public:
  HierarchyParser(Lexer& lex, BvhClip& clip) : lex_(lex), clip_(clip) {}

  void parse() {
    Token first = lex_.next("HIERARCHY");
    if (first.text != "HIERARCHY")
      throw error_at(lex_.source(), first.line,
                     "not a BVH file: expected 'HIERARCHY', found '" +
                         std::string(first.text.substr(0, 40)) + "'");
    Token t = lex_.next("ROOT");
    if (t.text != "ROOT")
      throw error_at(lex_.source(), t.line, "expected 'ROOT', found '" + std::string(t.text) + "'");
    while (true) {
      joint(-1, false);
      t = lex_.next("MOTION");
      if (t.text == "MOTION") break;
      if (t.text != "ROOT")
        throw error_at(lex_.source(), t.line,
                       "expected 'MOTION' or 'ROOT', found '" + std::string(t.text) + "'");
    }
  }

 private:
  void joint(int parent, bool end_site) {
    BvhJoint j;
    j.parent = parent;
    j.end_site = end_site;
    long line = lex_.line();
    if (end_site) {
      lex_.expect("Site");
      j.name = clip_.joints[static_cast<std::size_t>(parent)].name + "_End";
    } else {
      j.name = std::string(lex_.next("joint name").text);
    }
    if (clip_.joints.size() >= kMaxJoints) throw error_at(lex_.source(), line, "too many joints");
    lex_.expect("{");
    Token t = lex_.expect("OFFSET");
    j.offset.x = lex_.bounded_number("OFFSET x", j.name);
    j.offset.y = lex_.bounded_number("OFFSET y", j.name);
    j.offset.z = lex_.bounded_number("OFFSET z", j.name);
    int index = static_cast<int>(clip_.joints.size());
    t = lex_.next(end_site ? "'}'" : "CHANNELS");
    if (!end_site) {
      if (t.text != "CHANNELS")
        throw error_at(
            lex_.source(), t.line,
            "expected 'CHANNELS' for joint '" + j.name + "', found '" + std::string(t.text) + "'");
      Token count_tok = lex_.next("channel count");
      double count;
      if (!to_double(count_tok.text, count) || count != std::floor(count) || count < 0 || count > 6)
        throw error_at(lex_.source(), count_tok.line,
                       "channel count must be 0 to 6, found '" + std::string(count_tok.text) + "'");
      for (int c = 0; c < static_cast<int>(count); ++c) {
        Token name = lex_.next("channel name");
        BvhChannel ch;
        if (!parse_channel(name.text, ch))
          throw error_at(lex_.source(), name.line,
                         "unknown channel '" + std::string(name.text) + "' for joint '" + j.name +
                             "' (expected X/Y/Z position or rotation)");
        for (auto existing : j.channels)
          if (existing == ch)
            throw error_at(lex_.source(), name.line,
                           "channel '" + std::string(name.text) + "' listed twice");
        j.channels.push_back(ch);
      }
      j.first_channel = clip_.channels_per_frame;
      clip_.channels_per_frame += static_cast<int>(count);
      clip_.joints.push_back(std::move(j));
      t = lex_.next("'}'");
      while (t.text != "}") {
        if (t.text == "JOINT")
          joint(index, false);
        else if (t.text == "End")
          joint(index, true);
        else
          throw error_at(
              lex_.source(), t.line,
              "expected 'JOINT', 'End Site' or '}', found '" + std::string(t.text) + "'");
        t = lex_.next("'}'");
      }
    } else {
      clip_.joints.push_back(std::move(j));
      if (t.text != "}")
        throw error_at(lex_.source(), t.line,
                       "expected '}' after End Site OFFSET, found '" + std::string(t.text) + "'");
    }
  }

  Lexer& lex_;
  BvhClip& clip_;
};

// Splits the next line off `text` (from `pos`), without its '\r\n' or '\n'.
bool next_line(std::string_view text, std::size_t& pos, std::string_view& line) {
  if (pos >= text.size()) return false;
  std::size_t end = text.find('\n', pos);
  if (end == std::string_view::npos) end = text.size();
  line = text.substr(pos, end - pos);
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  pos = end + 1;
  return true;
}

bool blank(std::string_view s) {
  return s.find_first_not_of(" \t\r\f\v") == std::string_view::npos;
}

}  // namespace

Skeleton BvhClip::skeleton() const {
  Skeleton s;
  for (const auto& j : joints) {
    s.names.push_back(j.name);
    s.parents.push_back(j.parent);
  }
  return s;
}

BvhClip parse_bvh(std::string_view text, const std::string& source) {
  // Lines ended by a lone '\r' (classic Mac OS) become '\n' lines, so line numbers count them.
  std::string normalised;
  for (std::size_t i = 0; i < text.size(); ++i)
    if (text[i] == '\r' && (i + 1 == text.size() || text[i + 1] != '\n')) {
      normalised.assign(text);
      for (std::size_t k = i; k < normalised.size(); ++k)
        if (normalised[k] == '\r' && (k + 1 == normalised.size() || normalised[k + 1] != '\n'))
          normalised[k] = '\n';
      text = normalised;
      break;
    }
  BvhClip clip;
  clip.source = source;
  if (text.size() >= 3 && static_cast<unsigned char>(text[0]) == 0xEF &&
      static_cast<unsigned char>(text[1]) == 0xBB && static_cast<unsigned char>(text[2]) == 0xBF)
    text.remove_prefix(3);  // UTF-8 byte-order mark
  Lexer lex(text, source);
  HierarchyParser(lex, clip).parse();

  // "Frames: N" and "Frame Time: t"; the colon may be glued to the number.
  Token t = lex.next("'Frames:'");
  std::string_view frames_text;
  if (t.text == "Frames:")
    frames_text = lex.next("frame count").text;
  else if (t.text.starts_with("Frames:"))
    frames_text = t.text.substr(7);
  else
    throw error_at(source, t.line, "expected 'Frames:', found '" + std::string(t.text) + "'");
  double frames;
  if (!to_double(frames_text, frames) || frames != std::floor(frames) || frames < 1)
    throw error_at(
        source, t.line,
        "frame count must be a positive integer, found '" + std::string(frames_text) + "'");
  if (frames * std::max(1, clip.channels_per_frame) > kMaxValues)
    throw error_at(source, t.line, "frame count " + std::string(frames_text) + " is too large");
  clip.frames = static_cast<int>(frames);

  lex.expect("Frame");
  t = lex.next("'Time:'");
  std::string_view time_text;
  if (t.text == "Time:")
    time_text = lex.next("frame time").text;
  else if (t.text.starts_with("Time:"))
    time_text = t.text.substr(5);
  else
    throw error_at(source, t.line,
                   "expected 'Frame Time:', found 'Frame " + std::string(t.text) + "'");
  if (!to_double(time_text, clip.frame_time) || clip.frame_time <= 0)
    throw error_at(
        source, t.line,
        "frame time must be a positive number of seconds, found '" + std::string(time_text) + "'");
  // 10 kHz to one frame every 10 s: beyond that the file's rate is wrong, and its take would be
  // resampled to nothing (1e-300 s per frame) or to hours.
  if (clip.frame_time < 1e-4 || clip.frame_time > 10)
    throw error_at(
        source, t.line,
        "frame time " + std::string(time_text) + " s is out of range (0.0001 to 10 seconds)");

  // Frame rows: exactly one non-blank line per frame, each with every channel's value.
  lex.skip_to_next_line();
  std::size_t pos = lex.pos();
  long line_no = lex.line() - 1;
  // Reserve no more than the rest of the file can hold (each value takes at least 2 bytes),
  // so a wrong 'Frames:' count fails with a message instead of a huge allocation.
  clip.values.reserve(std::min(
      static_cast<std::size_t>(clip.frames) * static_cast<std::size_t>(clip.channels_per_frame),
      (text.size() - pos) / 2 + 1));
  // The joint and channel of every column of a frame row, for messages.
  std::vector<std::pair<std::string, BvhChannel>> columns;
  for (const auto& j : clip.joints)
    for (auto ch : j.channels) columns.emplace_back(j.name, ch);
  int frame = 0;
  std::string_view line;
  while (next_line(text, pos, line)) {
    ++line_no;
    if (blank(line)) continue;
    if (frame == clip.frames)
      throw error_at(
          source, line_no,
          "more frame rows than the " + std::to_string(clip.frames) + " that 'Frames:' declares");
    int count = 0;
    std::size_t i = 0;
    while (true) {
      while (i < line.size() &&
             (line[i] == ' ' || line[i] == '\t' || line[i] == '\f' || line[i] == '\v'))
        ++i;
      if (i >= line.size()) break;
      std::size_t start = i;
      while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\f' &&
             line[i] != '\v')
        ++i;
      std::string_view word = line.substr(start, i - start);
      double v;
      if (!to_double(word, v))
        throw error_at(source, line_no,
                       "frame " + std::to_string(frame + 1) + ": value " +
                           std::to_string(count + 1) + " is not a finite number: '" +
                           std::string(word.substr(0, 40)) + "'");
      if (++count > clip.channels_per_frame) break;
      if (std::fabs(v) > kMaxMagnitude) {
        const auto& [joint, channel] = columns[static_cast<std::size_t>(count - 1)];
        throw error_at(source, line_no,
                       "frame " + std::to_string(frame + 1) + ": " + joint + " " +
                           channel_name(channel) + " is " + format_value(v) +
                           ", out of range (|value| > 1e6)");
      }
      clip.values.push_back(v);
    }
    if (count != clip.channels_per_frame)
      throw error_at(source, line_no,
                     "frame " + std::to_string(frame + 1) + " has " +
                         (count > clip.channels_per_frame
                              ? "more than " + std::to_string(clip.channels_per_frame)
                              : std::to_string(count)) +
                         " values, the hierarchy declares " +
                         std::to_string(clip.channels_per_frame) + " channels");
    ++frame;
  }
  if (frame != clip.frames)
    throw error_at(source, line_no,
                   "file ends after " + std::to_string(frame) + " of the " +
                       std::to_string(clip.frames) +
                       " frames that 'Frames:' declares (truncated?)");
  return clip;
}

BvhClip load_bvh(const std::string& path) {
  std::error_code ec;
  auto status = std::filesystem::status(path, ec);
  if (std::filesystem::is_directory(status))
    throw Error("cannot open " + path + ": it is a folder, not a BVH file");
  if (std::filesystem::exists(status) && !std::filesystem::is_regular_file(status))
    throw Error("cannot open " + path + ": not a regular file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error("cannot open " + path);
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw Error("cannot read " + path);
  return parse_bvh(ss.str(), path);
}

}  // namespace natlab
