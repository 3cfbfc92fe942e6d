// Fuzz target: parse_camera, the --camera "eye=X,Y,Z;target=X,Y,Z[;up=X,Y,Z][;fov=DEG]" text.
//
// Last input byte chooses the image size. A camera that parses must be one the stream can carry
// (camera_check.h).
#include <string>

#include "camera_check.h"
#include "fuzz_support.h"
#include "scene/camera_path.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  static constexpr int kSizes[4][2] = {{64, 48}, {1, 1}, {8192, 8192}, {7, 4096}};
  const int w = kSizes[options & 3][0], h = kSizes[options & 3][1];
  const std::string text(reinterpret_cast<const char*>(in.data()), in.size());
  StatusOr<Camera> c = parse_camera(text, w, h);
  fuzz::expect_one_line(c.status());
  if (!c.ok()) {
    IBRAC_FUZZ_EXPECT(c.status().message().rfind("camera: ", 0) == 0,
                      "error does not start with \"camera: \": %s", c.status().message().c_str());
    return 0;
  }
  IBRAC_FUZZ_EXPECT(c->width == w && c->height == h, "camera has the wrong size");
  fuzz::expect_streamable(*c, "--camera");
  return 0;
}
