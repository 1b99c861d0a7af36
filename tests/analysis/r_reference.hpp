#pragma once
// R's printed results, read by the tests that check natlab against R: the *_reference.txt files
// in tests/data/analysis, each the output of the .R script beside it (the script names the R
// calls; each block repeats them as comments). A file is a list of blocks:
//
//   // ---- TITLE                         a block begins (usually the data set's file name)
//   // any other comment                  skipped
//   KEY: { 1.5, -2e-3, Inf }              a record: numbers (NA and NaN are NaN)
//   KEY: 3621.49; KEY: 0.89; KEY: TRUE    several records on one line
//   KEY {"label", "", 0.06, 0.25}         quoted strings are the record's labels
//   KEY WORD : { ... }                    a bare word after the key is a label too (tukey Gen-Bln)
//
// A table R wrote with cat(..., sep = "\t") under a header line (ptukey_reference.tsv) is an
// RTable. Every lookup that finds nothing, or a different count of numbers than the test expects, throws
// an error naming the file, the line and the key, so a test fails instead of comparing nothing.
#include <string>
#include <vector>

namespace natlab::test {

struct RRecord {
  std::string key;
  std::vector<std::string> labels;  // quoted strings and bare words (TRUE, FALSE, Gen-Bln)
  std::vector<double> values;
  int line = 0;
};

class RBlock {
 public:
  std::string file, title;
  int line = 0;  // of the "// ---- TITLE" line
  std::vector<RRecord> records;

  // The one record named `key`; throws if there is none, more than one, or it does not hold
  // exactly `count` numbers.
  const RRecord& record(const std::string& key, std::size_t count) const;
  // Its numbers.
  const std::vector<double>& values(const std::string& key, std::size_t count) const {
    return record(key, count).values;
  }
  double value(const std::string& key) const { return values(key, 1)[0]; }
  // A record printed as TRUE or FALSE (R's logical).
  bool flag(const std::string& key) const;
  // Every record named `key`, in file order, each with `labels` labels and `count` numbers;
  // throws if there is none or one has another shape.
  std::vector<RRecord> rows(const std::string& key, std::size_t labels, std::size_t count) const;

 private:
  [[noreturn]] void fail(int at, const std::string& what) const;
};

class RReference {
 public:
  // Reads tests/data/analysis/NAME; throws if it cannot be opened or a line cannot be read.
  static RReference read(const std::string& name);
  // The block whose title is exactly `title`; throws naming the titles there are.
  const RBlock& block(const std::string& title) const;

  std::string file;
  std::vector<RBlock> blocks;
};

// A tab-separated table of numbers under a header line of column names (Inf, NA, NaN allowed).
struct RTable {
  // Reads tests/data/analysis/NAME; throws if it cannot be opened, is empty, or a row has another
  // number of fields than the header or a field that is not a number.
  static RTable read(const std::string& name);
  // The index of the column `name`; throws naming the columns there are.
  std::size_t column(const std::string& name) const;

  std::string file;
  std::vector<std::string> columns;
  std::vector<std::vector<double>> rows;
};

}  // namespace natlab::test
