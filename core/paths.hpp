#pragma once
// Where the shipped defaults live. NATLAB_HOME overrides the compiled-in repository path,
// so an installed or moved natlab still finds data/, models/ and protocols/.
#include <string>

namespace natlab::paths {

std::string home();             // repository root with data/, models/, protocols/
std::string default_dataset();  // data/bandai-namco.npz
std::string default_model();    // models/default.pt
std::string shared_data();      // ../shared/data beside the repository ("" if absent)

}  // namespace natlab::paths
