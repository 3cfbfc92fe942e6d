#include "encoder/frame_stats_writer.h"

#include <cstdio>

namespace ibrac {

void StatsLine::key(std::string_view k) {
  if (!body_.empty()) body_ += ',';
  body_ += '"';
  body_ += k;
  body_ += "\":";
}

void StatsLine::add_uint(std::string_view k, uint64_t v) {
  key(k);
  body_ += std::to_string(v);
}

void StatsLine::add_real(std::string_view k, double v, int decimals) {
  key(k);
  char buf[64];
  const int n = std::snprintf(buf, sizeof buf, "%.*f", decimals, v);
  body_.append(buf, static_cast<size_t>(n));
}

void StatsLine::add_text(std::string_view k, std::string_view text) {
  key(k);
  body_ += '"';
  body_ += text;
  body_ += '"';
}

void StatsLine::add_bool(std::string_view k, bool v) {
  key(k);
  body_ += v ? "true" : "false";
}

void StatsLine::add_null(std::string_view k) {
  key(k);
  body_ += "null";
}

}  // namespace ibrac
