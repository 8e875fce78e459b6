// A number in fixed notation with a given count of decimals ("%.*f"), for messages, reports and
// printed sheets: the one formatter of this kind in the core (nan and inf print as "nan", "inf").
#pragma once

#include <cstdio>
#include <string>

namespace lscal {

inline std::string fixed_decimals(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

}  // namespace lscal
