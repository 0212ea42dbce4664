#pragma once
// One way to ask "is my cache still valid?" (issue 16): every data object and GL context
// carries an identity, a number no later object takes again in this process (unlike an
// address, which a new object can reuse after a free). A cache stores the identities of what
// it was built from and compares them; it never keys on a pointer. Volume::identity(),
// ess::BrickInfo::identity, gl::Context::identity() (renewed when its objects are released).
#include <cstdint>

namespace voxflow {

// A fresh identity: 1, 2, 3, ... across all kinds of objects, thread-safe.
std::uint64_t nextIdentity();

}  // namespace voxflow
