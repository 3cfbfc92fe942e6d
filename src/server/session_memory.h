// What one `ibrac serve` session holds in memory, estimated from the image size and its
// transport, and the limit on it (--max-session-memory; docs/security.md section 6).
//
// A session's memory is its encoder's references and working images (color, depth, the
// residual's buffers), for a video transport also the video encoder's own state, and at most
// one frame being encoded and one being written. All of these scale with the image size,
// which is the server's (--size), so the limit is checked once, at start, for every transport
// a client could get; a session never grows past what it holds after its first frames.
//
// The factors are measured, not derived: RSS of one server holding 8 sessions, each after an
// I-frame and 4 P-frames (docs/results.md, "Memory per session"): IBRAC about 26 bytes per
// pixel, AV1 (libaom) about 5 MiB plus 58 bytes per pixel. They are rounded up here.
#pragma once

#include <algorithm>
#include <cstdint>
#include <string>
#include <vector>

#include "base/status.h"
#include "server/protocol.h"

namespace ibrac::server {

inline constexpr int64_t kDefaultMaxSessionMemoryMiB = 1024;

// Each reference slot beyond the first (`serve --references`) holds one more reference:
// color, depth codes, inverse depths, the translucent mask and the depth pyramid, about 17
// bytes per pixel (decoder/reference.h), rounded up.
inline constexpr uint64_t kExtraReferenceBytesPerPixel = 18;

inline uint64_t estimated_session_bytes(Transport transport, int width, int height,
                                        int references = 1) {
  const uint64_t pixels = static_cast<uint64_t>(width) * static_cast<uint64_t>(height);
  if (transport == Transport::kIbrac)
    return (uint64_t{1} << 20) + 32 * pixels +
           kExtraReferenceBytesPerPixel * pixels *
               static_cast<uint64_t>(std::max(references, 1) - 1);
  return (uint64_t{8} << 20) + 64 * pixels;
}

// Fails, naming the transport, the size and the limit, when a session of any transport a
// client could get would need more than `limit_mib`.
inline Status check_session_memory(const std::vector<Transport>& video_transports, int width,
                                   int height, int64_t limit_mib, int references = 1) {
  if (limit_mib < 1) return invalid_argument("--max-session-memory: must be at least 1 (MiB)");
  std::vector<Transport> all = video_transports;
  all.push_back(Transport::kIbrac);
  for (const Transport t : all) {
    const uint64_t need = estimated_session_bytes(t, width, height, references);
    if (need > static_cast<uint64_t>(limit_mib) << 20)
      return invalid_argument("--size " + std::to_string(width) + "x" + std::to_string(height) +
                              ": a session of the " + transport_name(t) +
                              " transport needs about " +
                              std::to_string((need + (uint64_t{1} << 20) - 1) >> 20) +
                              " MiB (references and codec state), more than --max-session-memory " +
                              std::to_string(limit_mib) + " MiB; use a smaller --size" +
                              (t == Transport::kIbrac ? "" : ", --transport ibrac") +
                              " or a larger --max-session-memory");
  }
  return Status::Ok();
}

}  // namespace ibrac::server
