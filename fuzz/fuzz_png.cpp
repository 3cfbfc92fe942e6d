// Fuzz target: read_png (imageio/png.h), which takes a path: the input is written to a .png
// first. libpng parses; what is ours is the size check before the allocation and the
// conversion setup. An image that loads must have the size its pixels say, within the limits,
// and must write back and read back to the same pixels.
#include "fuzz_support.h"
#include "imageio/png.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input in(data, size);
  const std::string path = fuzz::write_temp_file("in.png", in.span());
  StatusOr<ColorImage> img = read_png(path);
  fuzz::expect_names_file(img.status(), path);
  if (!img.ok()) return 0;
  IBRAC_FUZZ_EXPECT(img->width >= 1 && img->height >= 1 && img->width <= kMaxPngSide &&
                        img->height <= kMaxPngSide,
                    "PNG of %dx%d", img->width, img->height);
  IBRAC_FUZZ_EXPECT(img->pixels.size() == static_cast<size_t>(img->width) * img->height,
                    "pixel count does not match the size");
  // The round trip costs a PNG encode: small images only, to keep executions fast.
  if (img->pixels.size() > (size_t{1} << 16)) return 0;
  const std::string again = fuzz::write_temp_file("again.png", {});
  IBRAC_FUZZ_EXPECT(write_png(again, *img).ok(), "cannot write back a PNG that was read");
  const StatusOr<ColorImage> back = read_png(again);
  IBRAC_FUZZ_EXPECT(back.ok() && back->width == img->width && back->pixels == img->pixels,
                    "PNG round trip changed the pixels");
  return 0;
}
