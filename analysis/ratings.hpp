#pragma once
// The raw input of an analysis: one row per rating, read from the study app's long-format TSV
// files (DATADIR/sub-ID/beh/sub-ID_task-naturalness_beh.tsv) or any CSV/TSV with at least the
// columns participant, stimulus, rating and the grouping column (category by default). Header
// names, any order, extra columns allowed. A rating of "n/a" (BIDS) or "NA" is a missing response.
// The online study's data (`natlab export web`, docs/online-study.md) is read as jsPsych writes
// it: a CSV with jsPsych's trial_type and trial_index columns, a JSON array of trials (one file
// per participant), or JATOS's result file (several such arrays, one after another); only its
// natlab-rating trials of the main phase count (not practice, not instruction pages).
#include <string>
#include <vector>

namespace natlab::analysis {

struct Rating {
  std::string participant;
  std::string stimulus;
  std::string group;  // the value of the grouping column (ReadOptions::by)
  double value = 0;
  std::string session, repetition;  // "" where the file has no such column
  std::string where;                // "file:line", for messages
  // "lab" (the study app's tables), "online" (jsPsych data), or the file's own source column.
  // With ReadOptions::by = "source", a file without that column groups as its source.
  std::string source = "lab";
};

struct SkippedFile {
  std::string file;
  std::string reason;
};

struct RatingTable {
  std::vector<Rating> rows;
  std::vector<std::string> files;    // files read, in order
  std::vector<SkippedFile> skipped;  // files of a folder scan without the required columns
  long missing = 0;                  // "n/a" ratings left out
  long out_of_scale = 0;  // ratings off the scale, left out (ReadOptions::exclude_out_of_scale)
  std::vector<std::string>
      bad_rows;  // "file:line: why" of rows left out as incomplete (e.g. torn by a kill)
};

struct ReadOptions {
  std::string by = "category";        // grouping column
  int scale_min = 1, scale_max = 5;   // ratings are whole numbers in [scale_min, scale_max]
  bool exclude_out_of_scale = false;  // leave such ratings out (counted) instead of stopping
};

// Reads `text` (the whole file) named `name` for messages; `sep` is '\t' or ','.
// Throws natlab::Error "name:line: ..." on a missing or duplicated column, a non-numeric rating or
// one that is not a whole number on the scale (unless excluded). A row with the wrong number of
// fields (a write torn by a kill) is left out and named in RatingTable::bad_rows.
RatingTable parse_ratings(const std::string& text, const std::string& name, char sep,
                          const ReadOptions& options = {});

// jsPsych data of the online study: `json` true for JSON (one array of trials, or several one
// after another as JATOS writes them), false for jsPsych's CSV. Rows are the natlab-rating trials
// with phase "main"; their source is "online" unless they say otherwise. Throws natlab::Error
// "name: ..." as parse_ratings does; "name: trial I" names a JSON trial by its place in the file.
RatingTable parse_jspsych(const std::string& text, const std::string& name, bool json,
                          const ReadOptions& options = {});

// Files are read as named (.csv comma-separated, .json and JATOS's .txt as jsPsych data, anything
// else tab-separated; a .csv with jsPsych's trial_type and trial_index columns as jsPsych data);
// folders are scanned recursively for *.tsv, *.csv and *.json (a .json that is not jsPsych data,
// e.g. the study app's session files, is passed over), in sorted order, skipping *_events.tsv and, with a
// note in RatingTable::skipped, files whose header lacks a required column. Throws natlab::Error,
// also for a file named twice, two files with the same contents, and (where the files have
// session and repetition columns) a (participant, session, stimulus, repetition) rated twice.
RatingTable read_ratings(const std::vector<std::string>& paths, const ReadOptions& options = {});

}  // namespace natlab::analysis
