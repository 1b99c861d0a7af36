// A participant ID too long for a file name is a clear error (it used to end in
// "unexpected error" when the session file could not be created).
#include <gtest/gtest.h>

#include <fstream>

#include "core/error.hpp"
#include "experiment/data_log.hpp"
#include "test_support.hpp"

using namespace natlab;
using namespace natlab::experiment;

TEST(ParticipantId, LongerThan64CharactersIsAClearError) {
  EXPECT_NO_THROW(validate_participant_id(std::string(64, '7')));
  EXPECT_THROW_MSG(validate_participant_id(std::string(300, 'a')),
                   "participant ID is 300 characters long, at most 64 are allowed");
  EXPECT_THROW_MSG(participant_paths("/tmp/data", std::string(65, 'b')),
                   "participant ID is 65 characters long, at most 64 are allowed");
}

TEST(ParticipantId, DataFolderThatIsAFileIsAClearError) {
  test::TempDir dir;
  const std::string file = dir / "data";
  { std::ofstream(file) << "x"; }
  EXPECT_THROW_MSG(SessionLock lock(participant_paths(file, "01")),
                   "cannot create the participant folder " + file + "/sub-01/beh: Not a directory");
}
