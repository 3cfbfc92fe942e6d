// The slice view's messages (docs/protocol.md sections 3.2 `volume`, 3.5 and 4.5): what a
// volume stream tells the page about its data, and the answer to a `slice` request, a JSON
// text message followed by one binary message of the slice's values. The values travel raw
// (float32, the file's units) instead of as a picture, so that the page reads the value under
// the cursor without asking again and greys the slice by whatever window it shows.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "volume/volume_renderer.h"
#include "volume/volume_slice.h"

namespace ibrac::server {

// The `volume` object of a stream message: dims, sample type, value range in the file's
// units, the physical space's name and the slice counts per orientation.
std::string volume_info_json(const VolumeRenderer& volume);

struct SliceReply {
  std::optional<int64_t> id;
  int scene_index = 0;
  SliceGeometry geometry;
  std::vector<float> values;  // slice_values(): width * height, rows from the top
};

// The slice of `volume` that a request asks for, with its values; fails as slice_geometry().
[[nodiscard]] StatusOr<SliceReply> make_slice_reply(const VolumeRenderer& volume,
                                                    std::optional<int64_t> id, int scene_index,
                                                    SliceOrientation orientation, int position);

// The text half of the answer (section 3.5), and the binary half: the values as little-endian
// float32, width * height of them.
std::string slice_message(const SliceReply& reply, const VolumeRenderer& volume);
std::vector<uint8_t> slice_payload(const SliceReply& reply);

}  // namespace ibrac::server
