#pragma once
// The raw input of an analysis: one row per rating, read from the study app's long-format TSV
// files (DATADIR/sub-ID/beh/sub-ID_task-naturalness_beh.tsv) or any CSV/TSV with at least the
// columns participant, stimulus, rating and the grouping column (category by default). Header
// names, any order, extra columns allowed. A rating of "n/a" (BIDS) or "NA" is a missing response.
#include <string>
#include <vector>

namespace natlab::analysis {

struct Rating {
  std::string participant;
  std::string stimulus;
  std::string group;  // the value of the grouping column (ReadOptions::by)
  double value = 0;
};

struct SkippedFile {
  std::string file;
  std::string reason;
};

struct RatingTable {
  std::vector<Rating> rows;
  std::vector<std::string> files;     // files read, in order
  std::vector<SkippedFile> skipped;   // files of a folder scan without the required columns
  long missing = 0;                   // "n/a" ratings left out
};

struct ReadOptions {
  std::string by = "category";  // grouping column
};

// Reads `text` (the whole file) named `name` for messages; `sep` is '\t' or ','.
// Throws natlab::Error "name:line: ..." on a missing column, a short row or a non-numeric rating.
RatingTable parse_ratings(const std::string& text, const std::string& name, char sep, const ReadOptions& options = {});

// Files are read as named (.csv comma-separated, anything else tab-separated); folders are
// scanned recursively for *.tsv and *.csv, in sorted order, skipping *_events.tsv and, with a
// note in RatingTable::skipped, files whose header lacks a required column. Throws natlab::Error.
RatingTable read_ratings(const std::vector<std::string>& paths, const ReadOptions& options = {});

}  // namespace natlab::analysis
