#pragma once
// `dteach --version`: the project version and, in a git checkout, the `git describe` of the tree
// the binary was built from (generated at build time by version.cmake).
namespace dteach::cli {
[[nodiscard]] const char* version() noexcept;
}  // namespace dteach::cli
