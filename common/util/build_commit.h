// The git commit this binary was built from, for provenance (model files, data sets, results, reports).
//
// Stamped at build time, not at configure time: every build re-reads `git rev-parse --short=12 HEAD`
// (common/util/build_commit.cmake) and rewrites the generated source only when it changed, so a binary
// built after a commit names that commit without a re-run of cmake. A work tree with uncommitted changes
// to tracked files gives "<commit>-dirty": results from code no commit holds say so. Outside a git
// checkout (a source tarball): "unknown".
#pragma once

namespace prism {

const char* BuildCommit();

}  // namespace prism
