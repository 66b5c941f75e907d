#include "dyntraj/version.hpp"

namespace dyntraj {

const char* library_version() noexcept { return kVersion; }

}  // namespace dyntraj
