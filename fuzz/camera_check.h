// The property both camera fuzz targets check: a camera that the scene layer accepts from user
// input must be one the stream can carry, i.e. one that parse_frame_record accepts after
// write_frame_record (docs/bitstream.md section 3.3: finite, focal > 0, |position| <= 10^12,
// orthonormal basis). Otherwise `ibrac encode` would write a stream every decoder refuses.
#pragma once

#include <string>

#include "base/camera.h"
#include "decoder/bitstream.h"
#include "fuzz_support.h"

namespace ibrac::fuzz {

inline void expect_streamable(const Camera& c, const std::string& what) {
  SequenceHeader seq;
  seq.width = c.width;
  seq.height = c.height;
  seq.bounds = Aabb{Vec3(-1, -1, -1), Vec3(1, 1, 1)};
  seq.tolerance = 0.02;
  FrameHeader h;
  h.type = FrameType::kIntra;
  h.camera = c;
  const uint8_t payload[1] = {0};
  const std::vector<uint8_t> record = write_frame_record(h, payload);
  FrameHeader back;
  const Status s = parse_frame_record(record, 80, seq, &back);
  IBRAC_FUZZ_EXPECT(s.ok(), "%s: accepted a camera the stream cannot carry: %s", what.c_str(),
                    s.message().c_str());
  IBRAC_FUZZ_EXPECT(back.camera == c, "%s: camera changed through the stream", what.c_str());
}

}  // namespace ibrac::fuzz
