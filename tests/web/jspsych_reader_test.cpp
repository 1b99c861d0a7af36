// natlab analyze's reader of the online study's data (analysis/ratings.hpp, parse_jspsych):
// jsPsych's JSON and CSV, JATOS's result files, mixed with the lab app's tables.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "analysis/ratings.hpp"
#include "test_support.hpp"

namespace an = natlab::analysis;
using natlab::test::TempDir;

namespace {

// jsPsych trials as natlab-study.js writes them: an instruction page, a practice and two main trials.
const char* kParticipant = R"([
 {"trial_type":"html-keyboard-response","trial_index":3,"stimulus":"<div>Press SPACE, please</div>","participant":"p1","session":1,"source":"online"},
 {"trial_type":"natlab-rating","trial_index":4,"phase":"practice","trial":0,"stimulus":"aa","category":"Gen","repetition":1,"rating":2,"participant":"p1","session":1,"source":"online"},
 {"trial_type":"natlab-rating","trial_index":5,"phase":"main","trial":1,"stimulus":"bb","category":"Orig","repetition":1,"rating":4,"participant":"p1","session":1,"source":"online"},
 {"trial_type":"natlab-rating","trial_index":6,"phase":"main","trial":2,"stimulus":"aa","category":"Gen","repetition":1,"rating":null,"participant":"p1","session":1,"source":"online"},
 {"trial_type":"natlab-rating","trial_index":7,"phase":"main","trial":3,"stimulus":"cc","category":"Bln","repetition":1,"rating":3.0,"participant":"p1","session":1,"source":"online"}
])";

}  // namespace

TEST(JsPsychReader, TakesTheMainRatingTrialsOfJsonData) {
  an::RatingTable t = an::parse_jspsych(kParticipant, "p1.json", true);
  ASSERT_EQ(t.rows.size(), 2u);  // practice and pages left out, the null rating is missing
  EXPECT_EQ(t.missing, 1);
  EXPECT_EQ(t.rows[0].participant, "p1");
  EXPECT_EQ(t.rows[0].stimulus, "bb");
  EXPECT_EQ(t.rows[0].group, "Orig");
  EXPECT_EQ(t.rows[0].value, 4);
  EXPECT_EQ(t.rows[0].session, "1");
  EXPECT_EQ(t.rows[0].repetition, "1");
  EXPECT_EQ(t.rows[0].source, "online");
  EXPECT_EQ(t.rows[1].value, 3);
  EXPECT_EQ(t.rows[1].where, "p1.json: trial 5");
}

TEST(JsPsychReader, ReadsJatosResultFilesOfManyRuns) {
  // JATOS's "Export results" file: the result data of each run, one after another.
  std::string p2 = kParticipant;
  for (std::size_t at = p2.find("\"p1\""); at != std::string::npos; at = p2.find("\"p1\"", at))
    p2.replace(at, 4, "\"p2\"");
  an::RatingTable t =
      an::parse_jspsych(std::string(kParticipant) + "\n" + p2 + "\n", "jatos_results.txt", true);
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.rows[0].participant, "p1");
  EXPECT_EQ(t.rows[3].participant, "p2");
}

TEST(JsPsychReader, ReadsJsPsychCsvWithQuotedLineBreaks) {
  const std::string csv =
      "\xEF\xBB\xBFtrial_type,trial_index,stimulus,phase,category,repetition,rating,participant,"
      "session,source\r\n"
      "html-keyboard-response,0,\"<p>Line one,\nline \"\"two\"\"</p>\",,,,,p3,1,online\r\n"
      "natlab-rating,1,bb,main,Orig,1,5,p3,1,online\r\n"
      "natlab-rating,2,aa,main,Gen,1,,p3,1,online\r\n"
      "natlab-rating,3,cc,main,Bln,2,1,p3,1,online\r\n";
  an::RatingTable t = an::parse_jspsych(csv, "p3.csv", false);
  ASSERT_EQ(t.rows.size(), 2u) << (t.bad_rows.empty() ? "" : t.bad_rows[0]);
  EXPECT_EQ(t.missing, 1);
  EXPECT_EQ(t.rows[0].stimulus, "bb");
  EXPECT_EQ(t.rows[1].repetition, "2");
  EXPECT_TRUE(t.bad_rows.empty());
}

TEST(JsPsychReader, BadDataIsAClearError) {
  std::string bad = kParticipant;
  bad.replace(bad.find("\"rating\":4"), 10, "\"rating\":\"x\"");
  EXPECT_THROW_MSG(an::parse_jspsych(bad, "p1.json", true),
                   "p1.json: trial 3: rating 'x' is not a number (use n/a for no response)");
  bad = kParticipant;
  bad.replace(bad.find("\"rating\":4"), 10, "\"rating\":9");
  EXPECT_THROW_MSG(an::parse_jspsych(bad, "p1.json", true),
                   "p1.json: trial 3: rating '9' is not a whole number on the 1–5 scale (give the "
                   "scale with --scale MIN,MAX, or "
                   "leave such rows out with --exclude-out-of-scale)");
  EXPECT_NE(natlab::test::thrown_message([] {
              an::parse_jspsych("[{\"trial_type\": ", "cut.json", true);
            }).find("cut.json: not jsPsych data"),
            std::string::npos);
}

TEST(JsPsychReader, LabAndOnlineDataTogetherWithASource) {
  TempDir dir;
  std::filesystem::create_directories(dir.path / "lab/sub-L1/beh");
  std::ofstream(dir / "lab/sub-L1/beh/sub-L1_task-naturalness_beh.tsv")
      << "participant\tsession\ttrial\tstimulus\tcategory\trepetition\trating\nL1\t1\t1\taa\tGen\t1"
         "\t2\nL1\t1\t2\tbb\tOrig\t1\t5\n";
  // The lab app's JSON files beside its tables are not jsPsych data: passed over.
  std::ofstream(dir / "lab/sub-L1/beh/sub-L1_task-naturalness_run-1_session.json")
      << "{\"status\": \"complete\"}\n";
  std::ofstream(dir / "lab/sub-L1/beh/sub-L1_task-naturalness_beh.json")
      << "{\"rating\": {\"Description\": \"1-5\"}}\n";
  std::filesystem::create_directories(dir.path / "online");
  std::ofstream(dir / "online/natlab-naturalness-p1-session1.json") << kParticipant;
  an::RatingTable t = an::read_ratings({dir / "lab", dir / "online"});
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.rows[0].source, "lab");
  EXPECT_EQ(t.rows[3].source, "online");
  EXPECT_TRUE(t.skipped.empty()) << t.skipped[0].file << ": " << t.skipped[0].reason;
  // Grouped by source: the lab table has no source column and counts as lab.
  an::ReadOptions by_source;
  by_source.by = "source";
  t = an::read_ratings({dir / "lab", dir / "online"}, by_source);
  ASSERT_EQ(t.rows.size(), 4u);
  EXPECT_EQ(t.rows[0].group, "lab");
  EXPECT_EQ(t.rows[2].group, "online");
  // The same data given twice is refused, as for tables.
  std::ofstream(dir / "online/copy.json") << kParticipant;
  EXPECT_NE(natlab::test::thrown_message([&] {
              an::read_ratings({dir / "online"});
            }).find("has the same contents as"),
            std::string::npos);
}
