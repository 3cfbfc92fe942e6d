// The WebSocket protocol of `ibrac serve` (docs/protocol.md is the normative text; section
// numbers below refer to it): the client's JSON messages, parsed and validated, and the
// server's JSON messages, built. No networking here, so all of it is unit-tested without a
// socket.
//
// Every client byte is untrusted: parse_client_message() and check_view() return one-line
// invalid_argument Statuses saying which field is wrong and why; they never throw or abort.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "base/camera.h"
#include "base/status.h"
#include "base/vec3.h"
#include "encoder/encoder.h"
#include "volume/transfer_function.h"
#include "volume/volume_slice.h"

namespace ibrac::server {

inline constexpr int kProtocolVersion = 8;
// Largest client message the server reads (section 4); a larger one closes the connection
// with WebSocket close code 1009.
inline constexpr size_t kMaxClientMessageBytes = 64 * 1024;

// Section 4.2: a camera as orbit parameters around a target. The server turns them into the
// exact Camera (look_at) and the frame record carries that camera, so the client never needs
// the server's sin/cos to decode.
struct OrbitView {
  double azimuth = 0;     // degrees around +y; 0 looks from +z towards -z
  double elevation = 15;  // degrees above the horizontal plane through the target
  double distance = 1;    // eye to target, world units
  Vec3 target;
  double fov = 40;  // vertical field of view, degrees
};

// Section 4.2 limits, relative to the scene's bounding radius R so that one rule serves every
// scene: |elevation| <= 89, distance in [1e-3 R, 1e3 R], target within 100 R of the center.
inline constexpr double kMaxElevation = 89.0;
inline constexpr double kMaxAbsAzimuth = 1e6;
inline constexpr double kMinFov = 5.0, kMaxFov = 120.0;

// The scene's default viewpoint (scene/camera_path.h default_camera) as orbit parameters.
OrbitView default_view(const Aabb& bounds, int width, int height);

// Rejects views outside the limits above for a scene with these bounds.
Status check_view(const OrbitView& view, const Aabb& bounds);

// The exact camera of a view: eye = target + distance * (cos e sin a, sin e, cos e cos a),
// looking at the target with +y up.
StatusOr<Camera> orbit_camera(const OrbitView& view, int width, int height);

// Section 2.1: how frames travel. kIbrac is the IBRAC stream of bitstream.md (version 1's only
// one); the others are the video streams of docs/video-stream.md.
enum class Transport { kIbrac, kAv1, kVp9, kH264 };
const char* transport_name(Transport t);  // "ibrac", "av1", "vp9", "h264"

// `serve --transport`: "auto" allows av1, vp9 and h264 (the server takes the first of them the
// client decodes), "av1", "vp9" or "h264" allows that one, "ibrac" none. The result is the list
// of allowed video transports; the IBRAC stream is always the fallback.
StatusOr<std::vector<Transport>> parse_transport_option(std::string_view value);

// The codecs the client decodes, from its WebSocket request target ("/ws?decoders=av1,vp9"),
// in its order of preference. Unknown names are skipped; no query: none (a version 1 client).
std::vector<Transport> client_decoders(std::string_view target);

// Section 2.1: the first of the client's decoders that the server allows, else kIbrac.
Transport choose_transport(const std::vector<Transport>& allowed,
                           const std::vector<Transport>& decodable);

enum class ClientMessageType {
  kCamera,
  kTolerance,
  kScene,
  kReset,
  kKeyframe,
  kQuality,
  kTransferFunction,
  kClip,
  kSlice
};

// Section 4.3: the most control points a transfer_function message may carry.
inline constexpr size_t kMaxTfPoints = 64;
inline constexpr size_t kMaxTfNameBytes = 64;

// Section 4: one parsed client message.
struct ClientMessage {
  ClientMessageType type = ClientMessageType::kCamera;
  std::optional<int64_t> id;  // echoed in the answer; absent or null: none
  OrbitView view;             // kCamera
  double tolerance = 0;       // kTolerance, in (0, 1]
  std::string scene;          // kScene, one of the names the hello message lists
  int crf = 0;                // kQuality, 0..63 (the transport's codec may allow less)
  TransferFunction tf;        // kTransferFunction, validated
  ClipSettings clip;          // kClip, validated (check_clip)
  // kSlice: which slice (section 4.5); the position is checked against the scene's volume by
  // the session (slice_geometry), here only against the largest side any volume may have.
  SliceOrientation slice = SliceOrientation::kAxial;
  int slice_position = 0;
};

// Parses and validates one text message. Scene-relative limits are check_view()'s job.
// On failure, out->id is still set when the message had a readable id, so that the error
// reply can name the request.
Status parse_client_message(std::string_view text, ClientMessage* out);

// Section 3: the server's text messages.
struct SceneInfo {
  std::string name;
  std::string description;  // ModelRenderer::describe()
};
// What the page's scene menu shows: a file's name without its folders ("data/ch2.nii.gz" ->
// "ch2.nii.gz"); other names as they are.
std::string scene_display_name(const std::string& name);
// hello lists the transfer-function presets (name, description, points) for the page's editor,
// and says whether frames come with the binary header (section 3.5) the client asked for, and
// whether their hashes follow them (section 3.7).
std::string hello_message(const std::vector<SceneInfo>& scenes, int width, int height,
                          bool binary_frame_header = false, bool hash_after = false);

struct StreamInfo {
  std::optional<int64_t> id;
  Transport transport = Transport::kIbrac;
  std::string codec;  // video transports: the WebCodecs codec string of the stream
  int crf = -1;       // video transports: the encoder's quality setting (-1: its default)
  int64_t max_bitrate = 0;
  int scene_index = 0;
  std::string scene;
  int width = 0, height = 0;
  EncoderConfig config;
  Aabb bounds;  // the scene's, as the sequence header carries them (grown slightly)
  OrbitView default_view;
  // Volume scenes (section 3.2): the stream's transfer function and the data's value histogram
  // (value_histogram()); null for meshes.
  const TransferFunction* tf = nullptr;
  const std::vector<double>* histogram = nullptr;
  ClipSettings clip;  // the stream's clip (section 3.2)
  // Volume scenes: what the slice view needs before its first slice (section 3.2 `volume`).
  std::optional<std::string> volume_json;  // volume_info_json(), already built
};
std::string stream_message(const StreamInfo& info);

// Section 3.3. What the page shows for a frame: kDerived an IBRAC P-frame's derived image, kExact
// a lossless full render (an IBRAC I-frame, or the rest frame of a video transport), kVideo a
// frame through the video codec.
enum class FrameKind { kDerived, kExact, kVideo };
struct FrameInfo {
  std::optional<int64_t> id;
  FrameStats stats;           // of the IBRAC build; bytes = the whole binary message
  std::string hash;           // 16 hex digits (section 3.3)
  bool hash_follows = false;  // section 3.7: no hash here, a hash message follows
  OrbitView view;
  FrameKind kind = FrameKind::kDerived;
  bool key = false;              // video: the packet is a key frame
  double rendered_fraction = 0;  // pixels R_M ray-cast for this frame / frame pixels
  size_t depth_bytes = 0;        // video: bytes of the preview-depth record, 0 if none
  double video_encode_ms = 0;    // video: the codec's time, after encode_ms (not in it)
  Vec3 eye;                      // video: the camera's exact position (its record has none)
};
std::string frame_message(const FrameInfo& frame);

std::string error_message(std::optional<int64_t> id, const std::string& message);

}  // namespace ibrac::server
