// The machine's memory, for refusing a configuration that cannot be
// allocated before anything is (a one-line error instead of std::bad_alloc).
#pragma once

#include <string>

namespace shearlab::core {

/// Physical memory of this machine in bytes (sysconf), 0 if unknown.
double physical_memory_bytes();

/// "1.5 GB", "730 MB", "12 kB" (powers of 1000, 2 significant digits at least).
std::string format_bytes(double bytes);

}  // namespace shearlab::core
