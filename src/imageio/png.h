// PNG files for ColorImage: what `ibrac render` writes and what tools read back to compare.
//
// write_png writes 8-bit RGB, no interlace. read_png accepts any PNG libpng can read and
// converts it to 8-bit RGB (palette and gray expanded, 16-bit channels reduced, alpha
// dropped), so a frame saved by another tool can be compared too. Every error is a Status
// naming the file; a damaged or hostile file never crashes, and the image size is checked
// against a limit before anything is allocated.
#pragma once

#include <string>

#include "base/image.h"
#include "base/status.h"

namespace ibrac {

// Largest width or height read_png accepts (the CLI's --size limit is 8192).
inline constexpr int kMaxPngSide = 16384;

Status write_png(const std::string& path, const ColorImage& image);
StatusOr<ColorImage> read_png(const std::string& path);

}  // namespace ibrac
