// core/toml_section: the one reader of natlab's TOML files ("one protocol, read once").
#include "core/toml_section.hpp"

#include <fstream>

#include "core/field_check.hpp"
#include "test_support.hpp"

namespace natlab {
namespace {

// An options struct of "another library", with its own ranges.
struct Style {
  int width = 640;
  double line = 2;
  void validate() const {
    require_in_range("width", static_cast<long>(width), 16, 8192);
    require_in_range("line", line, 0.0, 50.0, true);
  }
};

Style read_style(const std::string& text) {
  TomlFile file(text, "p.toml");
  TomlSection root = file.root();
  Style s;
  auto render = root.table("render");
  if (render) {
    render->integer("width", s.width);
    render->number("line", s.line);
    render->validate([&] { s.validate(); });
    render->finish();
  }
  root.finish();
  return s;
}

TEST(TomlSection, ReadsTypedValuesAndLeavesAbsentOnesAlone) {
  Style s = read_style("[render]\nwidth = 800\n");
  EXPECT_EQ(s.width, 800);
  EXPECT_EQ(s.line, 2);
  EXPECT_EQ(read_style("[render]\nline = 3\n").line, 3.0);  // an integer is a number
}

TEST(TomlSection, OwnersRangeGetsTheLineOfItsKey) {
  EXPECT_THROW_MSG(read_style("[render]\nwidth = 800\n\nline = 80\n"),
                   "p.toml:4: render.line: must be in (0, 50], not 80");
  EXPECT_THROW_MSG(read_style("[render]\nwidth = 8\n"),
                   "p.toml:2: render.width: must be 16..8192, not 8");
  // The same check outside a file names the field alone.
  Style bad;
  bad.line = 0;
  EXPECT_THROW_MSG(bad.validate(), "line: must be in (0, 50], not 0");
}

TEST(TomlSection, UnknownKeysNameTheNearestKnownKey) {
  EXPECT_THROW_MSG(read_style("[render]\nwidht = 800\n"),
                   "p.toml:2: render.widht: unknown key (did you mean 'width'?)");
  EXPECT_THROW_MSG(read_style("[render]\nwid = 800\n"),
                   "p.toml:2: render.wid: unknown key (did you mean 'width'?)");
  EXPECT_THROW_MSG(read_style("[render]\ncolour = 1\n"),
                   "p.toml:2: render.colour: unknown key (known: line, width)");
  EXPECT_EQ(nearest_name("repetitons", {"repetitions", "seed"}), "repetitions");
  EXPECT_EQ(nearest_name("xyz", {"repetitions", "seed"}), "");
}

TEST(TomlSection, WrongTypesAndNonFiniteNumbersAreErrors) {
  EXPECT_THROW_MSG(read_style("[render]\nwidth = \"800\"\n"),
                   "p.toml:2: render.width: expected an integer");
  EXPECT_THROW_MSG(read_style("[render]\nline = nan\n"),
                   "p.toml:2: render.line: must be a finite number, not nan");
  EXPECT_THROW_MSG(read_style("render = 3\n"), "p.toml:1: render: expected a table [render]");
  EXPECT_EQ(test::thrown_message([] { read_style("[render\n"); }).substr(0, 9), "p.toml:1:");
}

TEST(TomlSection, FileKnowsTheLineOfEveryKey) {
  TomlFile file("a = 1\n[b]\nc = 2\n[b.d]\ne = 3\n", "f.toml");
  EXPECT_EQ(file.line("a"), 1);
  EXPECT_EQ(file.line("b.c"), 3);
  EXPECT_EQ(file.line("b.d.e"), 5);
  EXPECT_EQ(file.line("b.x"), 0);
  EXPECT_EQ(file.where("b.c"), "f.toml:3: b.c: ");
  EXPECT_EQ(file.where("b.x"), "f.toml: b.x: ");
}

TEST(TomlSection, ReadNamesAMissingFileOrAFolder) {
  test::TempDir dir;
  EXPECT_THROW_MSG(TomlFile::read(dir / "none.toml", "protocol"),
                   "cannot open protocol " + (dir / "none.toml") + ": no such file");
  EXPECT_THROW_MSG(TomlFile::read(dir.path.string(), "protocol"),
                   "cannot open protocol " + dir.path.string() + ": it is a folder, not a file");
  std::ofstream(dir / "p.toml") << "[render]\nwidth = 32\n";
  TomlFile file = TomlFile::read(dir / "p.toml", "protocol");
  int width = 0;
  file.root().table("render")->integer("width", width);
  EXPECT_EQ(width, 32);
}

}  // namespace
}  // namespace natlab
