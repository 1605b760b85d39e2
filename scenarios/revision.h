#pragma once
// The git revision the binary was built from, taken at build time by cmake/git_revision.cmake:
// `git rev-parse HEAD`, with "-dirty" when tracked files differed from HEAD, or "unknown"
// outside a checkout. Recorded in provenance.toml at every run and resume.

namespace fetalsim {
const char* gitRevision();
}  // namespace fetalsim
