// The [session] table of a protocol: thesis defaults and errors with file, line and key.
#include <gtest/gtest.h>

#include "core/error.hpp"
#include "experiment/session_protocol.hpp"
#include "test_support.hpp"

using namespace natlab::experiment;

namespace {
std::string error_of(const std::string& text) {
  return natlab::test::thrown_message([&] { parse_session_protocol(text, "study.toml"); });
}
}  // namespace

TEST(SessionProtocol, DefaultsAreTheThesis) {
  SessionProtocol p = parse_session_protocol("[stimuli]\ngen = 15\n", "study.toml");
  EXPECT_EQ(p.repetitions, 3);
  EXPECT_EQ(p.plays_per_trial, 2);
  EXPECT_EQ(p.scale.points, 5);
  EXPECT_EQ(p.scale.low_label, "most likely artificial");
  EXPECT_EQ(p.scale.high_label, "most likely natural");
  EXPECT_FALSE(p.confirm_response);
}

TEST(SessionProtocol, ReadsEveryKey) {
  SessionProtocol p = parse_session_protocol(
      "[session]\nrepetitions = 2\nplays_per_trial = 1\npractice_trials = 0\nbreak_every = 30\n"
      "inter_trial_interval_ms = 500\nfixation_ms = 0\nconfirm_response = true\nseed = 9\n"
      "instructions = [\"one\", \"two\", \"three\"]\n"
      "[session.scale]\npoints = 7\nlow_label = \"fake\"\nhigh_label = \"real\"\nquestion = "
      "\"Real?\"\n",
      "study.toml");
  EXPECT_EQ(p.repetitions, 2);
  EXPECT_EQ(p.plays_per_trial, 1);
  EXPECT_EQ(p.practice_trials, 0);
  EXPECT_EQ(p.break_every, 30);
  EXPECT_EQ(p.inter_trial_interval_ms, 500);
  EXPECT_EQ(p.fixation_ms, 0);
  EXPECT_TRUE(p.confirm_response);
  EXPECT_EQ(p.seed, 9u);
  EXPECT_EQ(p.instructions.size(), 3u);
  EXPECT_EQ(p.scale.points, 7);
  EXPECT_EQ(p.scale.question, "Real?");
}

TEST(SessionProtocol, ErrorsNameFileLineAndKey) {
  EXPECT_EQ(error_of("[session]\nrepetitons = 3\n"),
            "study.toml:2: session.repetitons: unknown key (did you mean 'repetitions'?)");
  EXPECT_EQ(error_of("[session]\npresent = \"film\"\n"),
            "study.toml:2: session.present: must be one of live, video, not 'film'");
  EXPECT_EQ(error_of("[session]\n\nrepetitions = \"three\"\n"),
            "study.toml:3: session.repetitions: expected an integer");
  EXPECT_EQ(error_of("[session]\nplays_per_trial = 0\n"),
            "study.toml:2: session.plays_per_trial: must be 1..10, not 0");
  EXPECT_EQ(error_of("[session.scale]\npoints = 1\n"),
            "study.toml:2: session.scale.points: must be 2..9, not 1");
  EXPECT_EQ(error_of("[session.scale]\nlow = \"x\"\n"),
            "study.toml:2: session.scale.low: unknown key (did you mean 'low_label'?)");
  EXPECT_EQ(error_of("[session.scale]\ncolour = \"x\"\n"),
            "study.toml:2: session.scale.colour: unknown key (known: high_label, low_label, "
            "points, question)");
  EXPECT_EQ(error_of("[session]\nconfirm_response = 1\n"),
            "study.toml:2: session.confirm_response: expected true or false");
  EXPECT_EQ(error_of("[session]\ninstructions = [\n  \"a\",\n  1]\n"),
            "study.toml:4: session.instructions: expected an array of strings");
  EXPECT_EQ(error_of("[session\n").substr(0, 13), "study.toml:1:");
}
