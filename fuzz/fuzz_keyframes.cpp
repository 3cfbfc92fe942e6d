// Fuzz target: key-frame JSON files through make_camera_path (docs/camera-paths.md, "Key-frame
// files"), which takes a path: the input is written to a .json file first.
//
// Last input byte: bit 0 gives --frames explicitly (bits 1..3 choose how many), bits 4..5 the
// image size. Every camera of a path that loads must be one the stream can carry
// (camera_check.h), and there must be as many as asked for.
#include <string>

#include "camera_check.h"
#include "fuzz_support.h"
#include "scene/camera_path.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  const std::string path = fuzz::write_temp_file("keys.json", in.span());
  static constexpr int kSizes[4][2] = {{64, 48}, {1, 1}, {8192, 8192}, {7, 4096}};
  static constexpr int kFrames[8] = {1, 2, 3, 10, 0, -1, 100000, 100001};
  PathSpec spec;
  spec.kind = path;
  spec.frames_given = (options & 1) != 0;
  spec.frames = kFrames[(options >> 1) & 7];
  const int w = kSizes[(options >> 4) & 3][0], h = kSizes[(options >> 4) & 3][1];
  const Aabb bounds{Vec3(-1, -2, -3), Vec3(1, 2, 3)};
  StatusOr<std::vector<Camera>> cams = make_camera_path(spec, bounds, w, h);
  if (!cams.ok()) {
    // "frames: ..." is about the spec, every other error about the file.
    if (cams.status().message().rfind("frames: ", 0) == 0)
      fuzz::expect_one_line(cams.status());
    else
      fuzz::expect_names_file(cams.status(), path);
    return 0;
  }
  IBRAC_FUZZ_EXPECT(!cams->empty(), "a path without cameras");
  if (spec.frames_given)
    IBRAC_FUZZ_EXPECT(cams->size() == static_cast<size_t>(spec.frames),
                      "%zu cameras for --frames %d", cams->size(), spec.frames);
  // Long paths: a sample of the interpolated cameras (and the last), to keep executions fast.
  const size_t stride = cams->size() > 1000 ? 97 : 1;
  for (size_t i = 0; i < cams->size(); i += stride) fuzz::expect_streamable((*cams)[i], path);
  fuzz::expect_streamable(cams->back(), path);
  return 0;
}
