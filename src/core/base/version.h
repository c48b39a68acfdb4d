// Version of the build. The git hash lives in one generated source file so a
// new commit recompiles only that file.
#pragma once

namespace higs {

const char* version();   // "0.1.0"
const char* git_hash();  // short hash of the commit the build was configured at

}  // namespace higs
