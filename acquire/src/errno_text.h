// The text of errno after a failed system call, for the error messages of the device backends
// (V4L2 ioctls, libgpiod calls): one definition for every backend.
#pragma once

#include <cerrno>
#include <cstring>
#include <string>

namespace lscal::acquire {

inline std::string errno_text() { return std::strerror(errno); }

}  // namespace lscal::acquire
