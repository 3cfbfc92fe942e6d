// --clip-box and --clip-plane (issue 12): the clip of render/clip.h from the command line,
// shared by every command that renders. Numbers are separated by commas.
#pragma once

#include <string>

#include "base/status.h"
#include "render/clip.h"

namespace ibrac::cli {

// box: "x0,y0,z0,x1,y1,z1", fractions of the model's bounds (empty: no box); plane:
// "nx,ny,nz,d", the normal pointing to the side cut away and d the offset from the center in
// bounding radii (empty: no plane). Errors start with the option's name.
StatusOr<ClipSettings> parse_clip_options(const std::string& box, const std::string& plane);

}  // namespace ibrac::cli
