#pragma once
// The version of this build and the git revision it was built from ("unknown" outside a
// git checkout; "-dirty" when the tree had uncommitted changes).

namespace monotag {

const char* Version();
const char* GitRevision();

}  // namespace monotag
