#include "cli/cli_clip_options.h"

#include <charconv>
#include <cmath>
#include <vector>

namespace ibrac::cli {
namespace {

// "1,2.5,-3" -> numbers; false on anything else (empty parts, garbage, non-finite values).
bool parse_numbers(const std::string& text, std::vector<double>* out) {
  out->clear();
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find(',', pos);
    if (end == std::string::npos) end = text.size();
    double v = 0;
    const char* first = text.data() + pos;
    const char* last = text.data() + end;
    const auto r = std::from_chars(first, last, v);
    if (first == last || r.ec != std::errc() || r.ptr != last || !std::isfinite(v)) return false;
    out->push_back(v);
    pos = end + 1;
  }
  return true;
}

}  // namespace

StatusOr<ClipSettings> parse_clip_options(const std::string& box, const std::string& plane) {
  ClipSettings clip;
  std::vector<double> v;
  if (!box.empty()) {
    if (!parse_numbers(box, &v) || v.size() != 6)
      return invalid_argument(
          "--clip-box: expected 6 numbers x0,y0,z0,x1,y1,z1 (fractions of the model's bounds, "
          "0..1), got '" +
          box + "'");
    clip.box = true;
    clip.box_lo = {v[0], v[1], v[2]};
    clip.box_hi = {v[3], v[4], v[5]};
  }
  if (!plane.empty()) {
    if (!parse_numbers(plane, &v) || v.size() != 4)
      return invalid_argument(
          "--clip-plane: expected 4 numbers nx,ny,nz,d (the normal points to the side cut "
          "away; d in bounding radii from the center, -1..1), got '" +
          plane + "'");
    clip.plane = true;
    clip.normal = {v[0], v[1], v[2]};
    clip.offset = v[3];
  }
  const Status s = check_clip(clip);
  if (!s.ok())
    return invalid_argument((s.message().rfind("box", 0) == 0 ? "--clip-box: " : "--clip-plane: ") +
                            s.message());
  return clip;
}

}  // namespace ibrac::cli
