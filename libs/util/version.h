// The version of this build: project(VERSION) from CMakeLists.txt and the git commit the
// tree was built from ("unknown" outside a checkout; "-dirty" with uncommitted changes).
// The commit is re-read at every build, so a binary never reports an older commit.
#ifndef SOFTARM_LIBS_UTIL_VERSION_H_
#define SOFTARM_LIBS_UTIL_VERSION_H_

#include <string_view>

namespace softarm::util {

std::string_view Version();
std::string_view GitCommit();

}  // namespace softarm::util

#endif  // SOFTARM_LIBS_UTIL_VERSION_H_
