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

namespace ibrac::server {

inline constexpr int kProtocolVersion = 1;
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

enum class ClientMessageType { kCamera, kTolerance, kScene, kReset };

// Section 4: one parsed client message.
struct ClientMessage {
  ClientMessageType type = ClientMessageType::kCamera;
  std::optional<int64_t> id;  // echoed in the answer; absent or null: none
  OrbitView view;             // kCamera
  double tolerance = 0;       // kTolerance, in (0, 1]
  std::string scene;          // kScene, one of the names the hello message lists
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
std::string hello_message(const std::vector<SceneInfo>& scenes, int width, int height);

struct StreamInfo {
  std::optional<int64_t> id;
  int scene_index = 0;
  std::string scene;
  int width = 0, height = 0;
  EncoderConfig config;
  Aabb bounds;  // the scene's, as the sequence header carries them (grown slightly)
  OrbitView default_view;
};
std::string stream_message(const StreamInfo& info);

std::string frame_message(std::optional<int64_t> id, const FrameStats& stats,
                          const std::string& hash, const OrbitView& view);

std::string error_message(std::optional<int64_t> id, const std::string& message);

}  // namespace ibrac::server
