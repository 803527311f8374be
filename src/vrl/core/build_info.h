#pragma once
// What build of vrl this is: recorded beside every result, so a table names the code and the
// instruction set that made it.

namespace vrl::core {

/// The project version and `git describe` of the source tree at build time, for example
/// "0.1.0+4892ef4-dirty"; the bare project version when the tree is not a git checkout.
const char* version();

/// The compiler, its -march and the floating-point flags every vrl target is built with.
const char* build_flags();

}  // namespace vrl::core
