// Camera paths: the deterministic camera sequences that `ibrac render`, `encode` and the
// benchmarks fly through a scene, and the --camera text format for a single viewpoint.
//
// docs/camera-paths.md is the normative description: the same spec, bounds and image size
// always give the same cameras, bit for bit, on any machine with IEEE doubles and the same
// libm. sin/cos are used here; that is fine because this runs on the server only and the
// stream carries the resulting cameras as exact numbers (docs/paper-notes.md, determinism rules).
// Errors from user input (a camera string, a key-frame file) are one-line Statuses naming
// the field or file and what is wrong; the command line names its flags (src/cli).
#pragma once

#include <string>
#include <vector>

#include "base/camera.h"
#include "base/status.h"
#include "base/vec3.h"

namespace ibrac {

// The default vertical field of view of every generated camera, degrees.
inline constexpr double kDefaultFovDegrees = 40.0;
// Elevation of the default viewpoint above the horizontal plane through the center, degrees.
inline constexpr double kDefaultElevationDegrees = 15.0;
// Limits on what a path may ask for.
inline constexpr int kMaxPathFrames = 100000;

struct PathSpec {
  std::string kind = "orbit";  // orbit | zoom | swing | path of a key-frame .json file
  int frames = 60;             // number of frames (key-frame files: see frames_given)
  bool frames_given = false;   // key-frame files: use `frames` instead of last key frame + 1
  double step_degrees = 2.0;   // azimuth step per frame (swing: near the middle of the arc)
  bool step_given = false;     // with turns: step_degrees sets the frame count
  // orbit and zoom: full turns the path makes (negative: the other way), 0 for none. Then
  // frames * step_degrees = 360 * turns: with frames_given the step follows from the frames,
  // otherwise the frames from the step, rounded, and the step is adjusted to close the turns.
  double turns = 0.0;
};

// The frame count and step a spec stands for once `turns` is applied (a spec without turns
// unchanged). Call after check_path_spec() has accepted it.
PathSpec resolve_turns(const PathSpec& spec);

// The default viewpoint: looks at the bounds' center from the +z side, 15 degrees above the
// horizontal, at the distance where the bounding sphere fits both the vertical and the
// horizontal field of view with 5% margin; vertical field of view 40 degrees; up is +y.
Camera default_camera(const Aabb& bounds, int width, int height);

// The checks of make_camera_path() that read no file: the kind is orbit, zoom, swing or a
// FILE.json; the frame count (when it applies) is 1..kMaxPathFrames; the step of orbit, zoom
// and swing is finite and within [-360, 360]; turns only on orbit and zoom, with at most one
// of frames and step given. Errors start with the field's name ("frames: ...", "kind: ...",
// "step_degrees: ...", "turns: ..."); a command line puts its flag there instead.
Status check_path_spec(const PathSpec& spec);

// The cameras of a path (docs/camera-paths.md). Fails as check_path_spec() does, or on a
// key-frame file that is missing or broken.
StatusOr<std::vector<Camera>> make_camera_path(const PathSpec& spec, const Aabb& bounds, int width,
                                               int height);

// Parses --camera "eye=X,Y,Z;target=X,Y,Z[;up=X,Y,Z][;fov=DEG]" (fov: vertical, degrees,
// default 40; up default 0,1,0). Errors start with "camera: ".
StatusOr<Camera> parse_camera(const std::string& text, int width, int height);

// A camera at `eye` looking at `target` with a vertical field of view in degrees. Fails (with
// `what` in front of the message) when eye == target, up is parallel to the view direction,
// or a value is not finite.
StatusOr<Camera> make_camera(const Vec3& eye, const Vec3& target, const Vec3& up,
                             double fov_degrees, int width, int height, const std::string& what);

}  // namespace ibrac
