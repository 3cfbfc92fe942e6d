// The binary frame header (docs/protocol.md section 3.5): what a `frame` text message says,
// in 112 bytes (136 for a video frame) at the start of the frame's one binary message, for a
// client that asks for it (`frame_header=binary` in its WebSocket request). The JSON header
// was about 320 bytes and a second WebSocket message per frame, while a video P-frame at
// serve's default quality is a few hundred bytes: the header was half of the wire.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "server/protocol.h"

namespace ibrac::server {

inline constexpr uint8_t kFrameHeaderBytes = 112;    // without the eye
inline constexpr uint8_t kFrameHeaderEyeBytes = 24;  // video frames: the eye, 3 x f64
inline constexpr uint8_t kFrameHeaderFlagP = 1;      // IBRAC built a P-frame (else an I-frame)
inline constexpr uint8_t kFrameHeaderFlagKey = 2;    // video: the packet is a key frame
inline constexpr uint8_t kFrameHeaderFlagId = 4;     // the request id field holds one
inline constexpr uint8_t kFrameHeaderFlagEye = 8;    // the eye follows the fixed part
// Bit 4 (version 6: a hidden reference) is reserved since version 7: the record's own `hidden`
// flag (bitstream.md 3.4) says it.
// Version 8 (section 3.7): the hash field is 0 and a hash message follows the frame.
inline constexpr uint8_t kFrameHeaderFlagHashFollows = 32;
inline constexpr uint8_t kFrameKindHash = 3;  // section 3.7: the binary hash message's kind
inline constexpr uint8_t kHashMessageBytes = 16;

// Section 2: the client asked for binary frame headers ("frame_header=binary" in the query).
bool client_wants_binary_frame_header(std::string_view target);

// Section 3.7: the client asked for each frame's hash after the frame ("frame_hash=after"),
// which the server grants only with binary frame headers.
bool client_wants_hash_after(std::string_view target);

// The header of `frame` followed by its records, the whole binary message.
std::vector<uint8_t> binary_frame_message(const FrameInfo& frame,
                                          const std::vector<uint8_t>& records);
// Section 3.7: the hash (16 hex digits) of frame `frame`, whose header said it follows.
std::vector<uint8_t> binary_hash_message(uint32_t frame, const std::string& hash);

}  // namespace ibrac::server
