#include "server/references_ahead.h"

#include <algorithm>
#include <cmath>

#include "encoder/encoder.h"

namespace ibrac::server {
namespace {

constexpr double kDegreesPerRadian = 180.0 / 3.14159265358979323846;

// The view as a point where view_change_degrees is about the Euclidean distance: azimuth and
// elevation in degrees, the zoom as the log of the distance in degrees (its "turn").
struct MotionPoint {
  double azimuth, elevation, zoom;
};

MotionPoint point_of(const OrbitView& v) {
  return {v.azimuth, v.elevation, std::log(std::max(v.distance, 1e-300)) * kDegreesPerRadian};
}

}  // namespace

void MotionHistory::add(const OrbitView& view) {
  views_.push_back(view);
  while (views_.size() > kMotionHistory) views_.pop_front();
}

std::optional<OrbitView> MotionHistory::ahead(double degrees) const {
  if (views_.size() < 2) return std::nullopt;
  // Views of another target or field of view are a jump, not a drag: no motion to follow.
  const OrbitView& last = views_.back();
  const OrbitView& first = views_.front();
  if (!(first.target == last.target) || first.fov != last.fov) return std::nullopt;
  const MotionPoint a = point_of(first), b = point_of(last);
  const double da = b.azimuth - a.azimuth, de = b.elevation - a.elevation, dz = b.zoom - a.zoom;
  const double speed = std::sqrt(da * da + de * de + dz * dz);
  if (!(speed > 1e-9) || !std::isfinite(speed)) return std::nullopt;
  const double s = degrees / speed;
  OrbitView out = last;
  out.azimuth = last.azimuth + da * s;
  out.elevation = std::clamp(last.elevation + de * s, -kMaxElevation, kMaxElevation);
  out.distance = std::exp((b.zoom + dz * s) / kDegreesPerRadian);
  if (!std::isfinite(out.azimuth) || !std::isfinite(out.distance) || !(out.distance > 0))
    return std::nullopt;
  return out;
}

AheadAction ahead_action(std::span<const Camera* const> held, const Camera* in_flight,
                         const Camera* probe, const Vec3& center, double max_angle) {
  if (!probe || !(max_angle > 0)) return AheadAction::kNothing;  // not moving: keep what runs
  bool served = false;
  for (const Camera* c : held)
    if (c && view_change_degrees(*c, *probe, center) <= max_angle) served = true;
  const bool flight_serves =
      in_flight && view_change_degrees(*in_flight, *probe, center) <= max_angle;
  if (flight_serves) return AheadAction::kNothing;
  if (served) return in_flight ? AheadAction::kDrop : AheadAction::kNothing;
  return in_flight ? AheadAction::kReplace : AheadAction::kStart;
}

std::optional<OrbitView> idle_reference_view(const MotionHistory& motion,
                                             std::span<const Camera> held, const Vec3& center,
                                             double max_angle, int width, int height) {
  if (!(max_angle > 0)) return std::nullopt;
  const double step = kIdleSearchStepFraction * max_angle;
  const int steps = static_cast<int>(std::lround(kIdleSearchFraction / kIdleSearchStepFraction));
  for (int k = 1; k <= steps; ++k) {
    const std::optional<OrbitView> v = motion.ahead(k * step);
    if (!v) return std::nullopt;
    const StatusOr<Camera> c = orbit_camera(*v, width, height);
    if (!c.ok()) return std::nullopt;
    bool covered = false;
    for (const Camera& h : held)
      if (view_change_degrees(h, *c, center) < max_angle) covered = true;
    if (!covered) return v;
  }
  return std::nullopt;
}

}  // namespace ibrac::server
