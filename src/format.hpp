// Short decimal text of a number, for error messages and descriptions (no I/O).
#pragma once

#include <cstdio>
#include <string>

namespace quadlab {

/// printf's %g with `digits` significant digits: 0.1 -> "0.1", 1e-7 -> "1e-07".
inline std::string FormatG(double v, int digits = 6) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.*g", digits, v);
  return buf;
}

}  // namespace quadlab
