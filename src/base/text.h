// Small text helpers for messages and parsers in every layer: ASCII lower case and numbers in
// few digits. Standard library only.
#pragma once

#include <sstream>
#include <string>

namespace ibrac {

// ASCII lower case (file extensions, header field names); other bytes are left as they are,
// whatever the locale.
inline std::string ascii_lower(std::string s) {
  for (char& c : s)
    if (c >= 'A' && c <= 'Z') c = static_cast<char>(c - 'A' + 'a');
  return s;
}

// `v` in at most `digits` significant digits, as iostreams print it ("0.05", "1e+12"): short
// enough for a message, exact enough to recognise the value.
inline std::string number_text(double v, int digits = 6) {
  std::ostringstream s;
  s.precision(digits);
  s << v;
  return s.str();
}

}  // namespace ibrac
