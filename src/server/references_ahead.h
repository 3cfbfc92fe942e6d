// References rendered AHEAD of the motion in `serve` (issue 10: no drag step waits for a full
// render). With references in the background (5.2 of docs/protocol.md) the plain rule renders a
// new reference only once the reference policy wants one, for the camera of that moment: the
// P-frames then go on from an ever older reference until the render is done, and the new one
// lies behind the camera by the time it arrives. Here the server watches the camera's recent
// motion and, while the held references still serve the camera, starts the render of the next
// one where the drag is going:
// - the motion: the mean velocity of the last few requested views in (azimuth, elevation,
//   zoom) degrees (zoom as view_change_degrees measures it, the log of the distance ratio);
// - the probe: the view `lead` degrees ahead along that velocity. When no held reference (nor
//   the one being rendered) lies within --max-angle of the probe, the camera will soon need
//   one, and the reference is rendered at `reach` degrees ahead of the camera;
// - a render in flight whose camera is no longer within --max-angle of the probe (the drag
//   turned back or aside) is dropped and replaced.
// The prediction only decides which references the server renders, and when: every reference
// still reaches the client as a hidden I-frame before a P-frame names it, so the stream is a
// valid version 2 stream whatever the prediction, and the P-frames are as exact as before.
#pragma once

#include <deque>
#include <optional>
#include <span>

#include "base/camera.h"
#include "server/protocol.h"

namespace ibrac::server {

// The last views a session was asked for, oldest first (at most kMotionHistory).
class MotionHistory {
 public:
  static constexpr size_t kMotionHistory = 4;
  void add(const OrbitView& view);
  void clear() { views_.clear(); }
  // The view `degrees` ahead of the newest along the recent motion; none when the views did
  // not move (or fewer than two are known). Elevation is clamped to the protocol's limit.
  std::optional<OrbitView> ahead(double degrees) const;

 private:
  std::deque<OrbitView> views_;
};

// What to do about the reference ahead, given the held references' cameras (null: an empty
// slot), the camera of the render in flight (null: none), and the views `lead` and `reach`
// degrees ahead of the camera (none: the camera is not moving).
enum class AheadAction { kNothing, kStart, kReplace, kDrop };
AheadAction ahead_action(std::span<const Camera* const> held, const Camera* in_flight,
                         const Camera* probe, const Vec3& center, double max_angle);

// --max-angle's fractions: the probe looks half of it ahead, the reference is rendered a whole
// --max-angle ahead of the camera (so the frames from the old reference to it lie within
// --max-angle of one of the two, and the P-frames between them name both).
inline constexpr double kAheadLeadFraction = 0.5;
inline constexpr double kAheadReachFraction = 1.0;

// Without references in the background (2 cores; web_server.cpp, frame_in_foreground): once a
// steadily moving camera is half of --max-angle from the nearest reference and moving away from
// it, the next reference is rendered half of --max-angle ahead of it (the frame waits for it as
// for any new reference). A drag then gets one full render each
// --max-angle, as with the reference rendered for the camera, but every frame lies within half
// of --max-angle of its reference instead of up to all of it: fewer possible hits for R_M, less
// of R_I's resampling error (docs/results.md, "References ahead without spare cores").
inline constexpr double kForegroundDueFraction = 0.5;
inline constexpr double kForegroundReachFraction = 0.5;

// References on the idle cores (`--background-references idle`, server/idle_references.h): the
// reference the foreground rule above will want is rendered before it is due, in the cores'
// idle time. Where it will be placed: the first view along the recent motion, in steps of
// kIdleSearchStepFraction of --max-angle up to kIdleSearchFraction of it, that no held reference
// covers within --max-angle (on a steady drag the view --max-angle past the newest reference,
// where the foreground rule puts it); none when the camera is not moving or the held ones
// cover the whole way. `held` holds the cameras of the references the frames may use.
inline constexpr double kIdleSearchStepFraction = 0.05;
inline constexpr double kIdleSearchFraction = 2.0;
std::optional<OrbitView> idle_reference_view(const MotionHistory& motion,
                                             std::span<const Camera> held, const Vec3& center,
                                             double max_angle, int width, int height);
// When the foreground rule wants its reference, the idle one is used if its camera lies within
// this fraction of --max-angle of the camera the rule chose (the drag went where it was
// predicted), else dropped; a planned idle reference that moves further than this from the one
// in flight (the motion turned) replaces it.
inline constexpr double kIdleMatchFraction = 0.25;

}  // namespace ibrac::server
