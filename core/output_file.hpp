#pragma once
// How natlab writes its outputs ("outputs never destroy inputs"):
//   - an output file is never one of the command's inputs, nor an existing device, fifo or folder
//     (check_output_file);
//   - it is written under a temporary name beside it (OUT.tmp-PID) and renamed at the end, so a
//     failed or killed command leaves the old file or none, never half a file (write_atomically);
//     temporary files of dead processes are removed by the next run (remove_stale_temps);
//   - an output folder that holds a stimulus set, or anything at all, is written into only when
//     the user says --force (prepare_output_folder);
//   - a command deletes only files it made, inside its own output folder, and never follows a
//     name from a manifest that is absolute, has "..", or resolves outside that folder
//     (remove_inside).
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace natlab::output {

// One input of a command: the option that names it ("--dataset", "the protocol") and its path.
struct Input {
  std::string what;
  std::string path;
};

// Throws natlab::Error "cannot open LABEL: no such file" / ": it is a folder, not KIND" / ": not a
// regular file" (a fifo or device would block a reader or stream forever). LABEL is how the
// message names the input (a path, or e.g. "model 'm.pt'"), KIND what it should be ("a file").
void check_input_file(const std::string& path, const std::string& label, const std::string& kind);

// The whole of a text file, after check_input_file; throws "cannot read LABEL: why".
std::string read_text_file(const std::string& path, const std::string& label);

// True when a and b name one existing file (also through links or other spellings).
bool same_file(const std::string& a, const std::string& b);

// Throws natlab::Error when `out` is one of `inputs`, or exists and is not a regular file.
// `what` names the output in the message, e.g. "--out".
void check_output_file(const std::string& out, const std::vector<Input>& inputs,
                       const std::string& what = "--out");

// OUT.tmp-PID, or with keep_extension NAME.tmp-PID.EXT (for writers that look at the extension).
std::string temp_path(const std::string& out, bool keep_extension = false);

// Calls write(temp), then renames temp to out. When write throws or the rename fails, removes
// temp and throws (natlab::Error "cannot write OUT: …" for the rename).
void write_atomically(const std::string& out,
                      const std::function<void(const std::string& temp)>& write,
                      bool keep_extension = false);
void write_text_atomically(const std::string& out, const std::string& text);

// Removes OUT.tmp-PID files beside `out` whose process PID no longer runs (left by a killed
// natlab); returns how many it removed.
int remove_stale_temps(const std::string& out);

// The format named by DIR/manifest.json ("natlab-stimulus-set", "natlab-motions", …), or "" when
// there is no manifest or it is not a JSON object with a "format" string.
std::string manifest_format(const std::string& dir);
inline constexpr const char* kStimulusSetFormat = "natlab-stimulus-set";

// What an output folder held before the command writes into it.
struct OutputFolder {
  bool existed = false;
  bool was_empty = true;
  std::string format;  // manifest_format of the folder before
};

// How an output folder that holds a stimulus set is treated: `replace_with_force` for the command
// that builds stimulus sets (stimuli build --force rebuilds it), `never` for every other command,
// whose manifest would replace the set's (the only record of which stimulus is Gen, Orig or Bln).
enum class StimulusSetFolder { replace_with_force, never };

// Checks the output folder `dir` of `command` (e.g. "sample"): throws natlab::Error when dir
// exists and is not a folder, when it holds a stimulus set (see StimulusSetFolder) or, without
// force, anything at all; when one of `inputs` is the folder itself. Creates nothing, so a command
// can check before its long work.
OutputFolder check_output_folder(const std::string& dir, bool force, const std::string& command,
                                 StimulusSetFolder stimulus_sets,
                                 const std::vector<Input>& inputs = {},
                                 const std::string& what = "--out");
// check_output_folder, then creates the folder (and its parents) when it does not exist.
OutputFolder prepare_output_folder(const std::string& dir, bool force, const std::string& command,
                                   StimulusSetFolder stimulus_sets,
                                   const std::vector<Input>& inputs = {},
                                   const std::string& what = "--out");

// Whether `name` (e.g. a file name read from a manifest) names a path inside `dir`: relative, no
// "..", and inside dir also once links are resolved.
bool is_inside(const std::string& dir, const std::string& name);

// Removes dir/name when it is inside dir (is_inside) and a regular file (not a link); returns
// whether it removed something. Never follows a name out of dir.
bool remove_inside(const std::string& dir, const std::string& name);

}  // namespace natlab::output
