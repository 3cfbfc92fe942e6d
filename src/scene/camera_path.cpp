#include "scene/camera_path.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <numbers>

#include "base/check.h"
#include "base/text.h"
#include "fileio/file_reader.h"

namespace ibrac {
namespace {

constexpr double kDegree = std::numbers::pi / 180.0;
// Fraction of the field of view the bounding sphere may fill: 5% margin.
constexpr double kFramingMargin = 1.05;
// swing: amplitude of the arc, degrees.
constexpr double kSwingAmplitudeDegrees = 30.0;
// zoom: the distance at the last frame, relative to the default distance.
constexpr double kZoomFinalScale = 0.55;
// The farthest from the origin a camera may be and still travel in a stream (bitstream.md 3.3).
constexpr double kMaxEyeDistance = 1e12;
// Key-frame files larger than this are refused before reading.
constexpr uint64_t kMaxKeyframeFileBytes = uint64_t{16} << 20;

// A number in an error message: ten significant digits tell 179.00001 from 179, and a
// user's 0.1 reads back as 0.1 (17 digits printed it as 0.10000000000000001).
std::string num(double v) {
  return number_text(v, 10);
}

double focal_for_fov(double fov_degrees, int height) {
  return 0.5 * height / std::tan(0.5 * fov_degrees * kDegree);
}

// The scene's center and bounding radius; an empty or degenerate box is treated as the unit
// sphere at its center (or the origin) so that a camera always exists.
void sphere_of(const Aabb& bounds, Vec3* center, double* radius) {
  if (bounds.empty()) {
    *center = Vec3{};
    *radius = 1.0;
    return;
  }
  *center = bounds.center();
  *radius = bounds.radius();
  if (!(*radius > 0.0) || !std::isfinite(*radius)) *radius = 1.0;
}

// The distance at which a sphere of `radius` fits both fields of view with the margin.
double framing_distance(double radius, double focal, int width, int height) {
  const double half_v = std::atan(0.5 * height / focal);
  const double half_h = std::atan(0.5 * width / focal);
  return kFramingMargin * radius / std::sin(std::min(half_v, half_h));
}

// A camera on the sphere of `distance` around `center`, azimuth measured from +z towards +x.
Camera orbit_camera(const Vec3& center, double distance, double azimuth_degrees,
                    double elevation_degrees, double focal, int width, int height) {
  const double az = azimuth_degrees * kDegree, el = elevation_degrees * kDegree;
  const Vec3 dir{std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az)};
  return look_at(center + dir * distance, center, Vec3{0, 1, 0}, focal, width, height);
}

struct Framing {
  Vec3 center;
  double distance;
  double focal;
};

// True when all eight corners of the box project inside the image, `margin` of the half-size
// away from its border, for a camera at `azimuth` and the default elevation.
bool box_fits(const Aabb& b, const Vec3& center, double distance, double azimuth, double focal,
              int width, int height) {
  const Camera c =
      orbit_camera(center, distance, azimuth, kDefaultElevationDegrees, focal, width, height);
  for (int i = 0; i < 8; ++i) {
    const Vec3 k{(i & 1) ? b.hi.x : b.lo.x, (i & 2) ? b.hi.y : b.lo.y, (i & 4) ? b.hi.z : b.lo.z};
    const Vec3 v = c.to_view(k);
    if (!(v.z > 0)) return false;
    const double u = focal * v.x / v.z, w = focal * v.y / v.z;
    if (std::fabs(u) > 0.5 * width / kFramingMargin || std::fabs(w) > 0.5 * height / kFramingMargin)
      return false;
  }
  return true;
}

// The default distance: the smallest at which the whole box fits the view (with the margin)
// from every azimuth of an orbit, found by bisection between the box's radius and the distance
// at which its bounding sphere fits. A box fills the view far better than its bounding sphere.
Framing default_framing(const Aabb& bounds, int width, int height) {
  Framing f;
  double radius;
  sphere_of(bounds, &f.center, &radius);
  f.focal = focal_for_fov(kDefaultFovDegrees, height);
  const double sphere_distance = framing_distance(radius, f.focal, width, height);
  if (bounds.empty()) {
    f.distance = sphere_distance;
    return f;
  }
  auto fits_all = [&](double d) {
    for (int a = 0; a < 360; a += 5)
      if (!box_fits(bounds, f.center, d, a, f.focal, width, height)) return false;
    return true;
  };
  double lo = radius, hi = sphere_distance;
  if (!fits_all(hi)) {
    f.distance = sphere_distance;
    return f;
  }
  for (int i = 0; i < 40; ++i) {
    const double mid = 0.5 * (lo + hi);
    (fits_all(mid) ? hi : lo) = mid;
  }
  f.distance = hi;
  return f;
}

bool parse_double(const std::string& text, double* out) {
  if (text.empty()) return false;
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end != text.c_str() + text.size() || errno == ERANGE || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

std::string trim(const std::string& s) {
  const size_t a = s.find_first_not_of(" \t");
  if (a == std::string::npos) return "";
  const size_t b = s.find_last_not_of(" \t");
  return s.substr(a, b - a + 1);
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  size_t start = 0;
  while (true) {
    const size_t p = s.find(sep, start);
    parts.push_back(s.substr(start, p == std::string::npos ? std::string::npos : p - start));
    if (p == std::string::npos) break;
    start = p + 1;
  }
  return parts;
}

bool is_builtin_path(const std::string& kind) {
  return kind == "orbit" || kind == "zoom" || kind == "swing";
}

// ---- key-frame files (docs/camera-paths.md, "Key-frame files") ----

struct Keyframe {
  int frame;
  Vec3 eye, target, up;
};

Status read_vec3(const nlohmann::json& j, const char* key, const std::string& where, Vec3* out) {
  if (!j.is_array() || j.size() != 3)
    return invalid_argument(where + ": \"" + key + "\" must be an array of three numbers");
  double v[3];
  for (int i = 0; i < 3; ++i) {
    if (!j[i].is_number())
      return invalid_argument(where + ": \"" + key + "\" must be an array of three numbers");
    v[i] = j[i].get<double>();
    if (!std::isfinite(v[i]))
      return invalid_argument(where + ": \"" + key + "\" has a value that is not finite");
  }
  *out = Vec3{v[0], v[1], v[2]};
  return Status::Ok();
}

// The eye's offset from the target a fraction s of the way between key frames with offsets
// p and q: the direction turns on the great circle from p's to q's (slerp), the distance
// changes linearly. Key frames at equal distance from one target therefore give an orbit
// around it, and offsets in the same direction a straight line, as linear interpolation would.
Vec3 orbit_offset(const Vec3& p, const Vec3& q, double s) {
  const double lp = length(p), lq = length(q);
  const Vec3 u = p / lp, v = q / lq;
  const double distance = lp + (lq - lp) * s;
  const double c = std::clamp(dot(u, v), -1.0, 1.0);
  const double angle = std::acos(c);
  Vec3 dir;
  if (angle < 1e-9) {
    dir = normalize(u + (v - u) * s);
  } else {
    const double sin_angle = std::sin(angle);
    dir = u * (std::sin((1.0 - s) * angle) / sin_angle) + v * (std::sin(s * angle) / sin_angle);
  }
  return dir * distance;
}

// Key frames whose eyes look at their targets from opposite directions have no shortest arc
// between them; the file must say which way to go with a key frame in between.
bool opposite_sides(const Keyframe& a, const Keyframe& b) {
  const Vec3 u = normalize(a.eye - a.target), v = normalize(b.eye - b.target);
  return dot(u, v) < -1.0 + 1e-9;
}

// A key as JSON writes it, quotes and escapes included: a key may hold an escaped newline
// (found by fuzz_keyframes), which printed as it is would split the one-line error.
std::string quoted_key(const std::string& key) {
  return nlohmann::json(key).dump(-1, ' ', false, nlohmann::json::error_handler_t::replace);
}

// The file's top level: only "fov" and "keyframes"; the field of view, default or given.
StatusOr<double> keyframe_file_fov(const nlohmann::json& root, const std::string& file) {
  if (!root.is_object())
    return invalid_argument(file + ": expected a JSON object with \"keyframes\"");
  for (auto it = root.begin(); it != root.end(); ++it) {
    if (it.key() != "fov" && it.key() != "keyframes")
      return invalid_argument(file + ": unknown key " + quoted_key(it.key()) +
                              " (expected \"fov\", \"keyframes\")");
  }
  double fov = kDefaultFovDegrees;
  if (root.contains("fov")) {
    const nlohmann::json& f = root["fov"];
    if (!f.is_number()) return invalid_argument(file + ": \"fov\" must be a number (degrees)");
    fov = f.get<double>();
    if (!(fov > 1.0 && fov < 179.0))
      return invalid_argument(file + ": \"fov\" must be in (1, 179) degrees, got " + num(fov));
  }
  return fov;
}

// One entry of "keyframes"; `where` names it in messages.
StatusOr<Keyframe> parse_keyframe(const nlohmann::json& j, const std::string& where) {
  if (!j.is_object()) return invalid_argument(where + ": must be an object");
  for (auto it = j.begin(); it != j.end(); ++it) {
    const std::string& key = it.key();
    if (key != "frame" && key != "eye" && key != "target" && key != "up")
      return invalid_argument(where + ": unknown key " + quoted_key(key) +
                              " (expected \"frame\", \"eye\", \"target\", \"up\")");
  }
  for (const char* required : {"frame", "eye", "target"}) {
    if (!j.contains(required)) return invalid_argument(where + ": missing \"" + required + "\"");
  }
  Keyframe kf;
  const nlohmann::json& f = j["frame"];
  if (!f.is_number_integer() || f.get<int64_t>() < 0 || f.get<int64_t>() >= kMaxPathFrames)
    return invalid_argument(where + ": \"frame\" must be an integer in 0.." +
                            std::to_string(kMaxPathFrames - 1));
  kf.frame = static_cast<int>(f.get<int64_t>());
  IBRAC_RETURN_IF_ERROR(read_vec3(j["eye"], "eye", where, &kf.eye));
  IBRAC_RETURN_IF_ERROR(read_vec3(j["target"], "target", where, &kf.target));
  kf.up = Vec3{0, 1, 0};
  if (j.contains("up")) IBRAC_RETURN_IF_ERROR(read_vec3(j["up"], "up", where, &kf.up));
  return kf;
}

// `count` cameras along the key frames (sorted by frame): between two key frames the target
// and up move linearly and the eye on orbit_offset(); before the first key frame and after the
// last one the camera holds still.
StatusOr<std::vector<Camera>> interpolate_keyframes(const std::vector<Keyframe>& frames, int count,
                                                    double fov, int width, int height,
                                                    const std::string& file) {
  std::vector<Camera> cameras;
  cameras.reserve(count);
  size_t k = 0;  // frames[k].frame <= i < frames[k+1].frame, once i reaches the first key
  for (int i = 0; i < count; ++i) {
    while (k + 1 < frames.size() && frames[k + 1].frame <= i) ++k;
    Vec3 eye = frames[k].eye, target = frames[k].target, up = frames[k].up;
    if (i > frames[k].frame && k + 1 < frames.size()) {
      const Keyframe& a = frames[k];
      const Keyframe& b = frames[k + 1];
      const double s = double(i - a.frame) / double(b.frame - a.frame);
      target = a.target + (b.target - a.target) * s;
      eye = target + orbit_offset(a.eye - a.target, b.eye - b.target, s);
      up = a.up + (b.up - a.up) * s;
    }
    IBRAC_ASSIGN_OR_RETURN(Camera c,
                           make_camera(eye, target, up, fov, width, height,
                                       file + ": frame " + std::to_string(i) + " (interpolated)"));
    cameras.push_back(c);
  }
  return cameras;
}

StatusOr<std::vector<Camera>> keyframe_path(const PathSpec& spec, int width, int height) {
  const std::string& file = spec.kind;
  IBRAC_ASSIGN_OR_RETURN(const std::vector<uint8_t> text, read_file(file, kMaxKeyframeFileBytes));
  nlohmann::json root;
  try {
    root = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    std::string what = e.what();
    const size_t close = what.find("] ");
    if (close != std::string::npos) what = what.substr(close + 2);
    return invalid_argument(file + ": not valid JSON: " + what);
  }
  IBRAC_ASSIGN_OR_RETURN(const double fov, keyframe_file_fov(root, file));
  if (!root.contains("keyframes") || !root["keyframes"].is_array() || root["keyframes"].empty())
    return invalid_argument(file + ": \"keyframes\" must be a non-empty array");
  const nlohmann::json& keys = root["keyframes"];
  if (keys.size() > static_cast<size_t>(kMaxPathFrames))
    return limit_exceeded(file + ": more than " + std::to_string(kMaxPathFrames) + " key frames");

  std::vector<Keyframe> frames;
  for (size_t k = 0; k < keys.size(); ++k) {
    const std::string where = file + ": key frame " + std::to_string(k);
    IBRAC_ASSIGN_OR_RETURN(const Keyframe kf, parse_keyframe(keys[k], where));
    if (!frames.empty() && kf.frame <= frames.back().frame)
      return invalid_argument(where + ": frame " + std::to_string(kf.frame) +
                              " does not come after the previous key frame's " +
                              std::to_string(frames.back().frame));
    // Reject a degenerate key frame here, where its index is known.
    IBRAC_ASSIGN_OR_RETURN(Camera unused,
                           make_camera(kf.eye, kf.target, kf.up, fov, width, height, where));
    (void)unused;
    if (!frames.empty() && opposite_sides(frames.back(), kf))
      return invalid_argument(where + ": the eye is on the opposite side of the target from key " +
                              "frame " + std::to_string(k - 1) +
                              "'s, so no arc leads there; add a key frame between them");
    frames.push_back(kf);
  }
  const int count = spec.frames_given ? spec.frames : frames.back().frame + 1;
  return interpolate_keyframes(frames, count, fov, width, height, file);
}

}  // namespace

Camera default_camera(const Aabb& bounds, int width, int height) {
  IBRAC_CHECK(width > 0 && height > 0);
  const Framing f = default_framing(bounds, width, height);
  return orbit_camera(f.center, f.distance, 0.0, kDefaultElevationDegrees, f.focal, width, height);
}

StatusOr<Camera> make_camera(const Vec3& eye, const Vec3& target, const Vec3& up,
                             double fov_degrees, int width, int height, const std::string& what) {
  IBRAC_CHECK(width > 0 && height > 0);
  for (const Vec3* v : {&eye, &target, &up}) {
    if (!std::isfinite(v->x) || !std::isfinite(v->y) || !std::isfinite(v->z))
      return invalid_argument(what + ": a coordinate is not a finite number");
  }
  if (!(fov_degrees > 1.0 && fov_degrees < 179.0))
    return invalid_argument(what + ": fov must be in (1, 179) degrees, got " + num(fov_degrees));
  // docs/bitstream.md section 3.3: a stream carries only cameras within 10^12 of the origin.
  if (!(length(eye) <= kMaxEyeDistance))
    return invalid_argument(what + ": eye is farther than 1e12 from the origin");
  const Vec3 d = target - eye;
  const double scale = std::max({1.0, length(eye), length(target)});
  if (!(length(d) > 1e-12 * scale))
    return invalid_argument(what + ": eye and target are the same point");
  if (!(length(up) > 0.0)) return invalid_argument(what + ": up is the zero vector");
  if (!(length(cross(normalize(d), normalize(up))) > 1e-9))
    return invalid_argument(what + ": up is parallel to the view direction");
  return look_at(eye, target, up, focal_for_fov(fov_degrees, height), width, height);
}

Status check_path_spec(const PathSpec& spec) {
  const std::string& k = spec.kind;
  const bool keyframe_file = k.size() > 5 && k.compare(k.size() - 5, 5, ".json") == 0;
  if (!is_builtin_path(k) && !keyframe_file)
    return invalid_argument("kind: unknown path '" + k +
                            "' (expected orbit, zoom, swing or a key-frame FILE.json)");
  // A key-frame file sets its own length unless frames are given.
  if ((!keyframe_file || spec.frames_given) && (spec.frames < 1 || spec.frames > kMaxPathFrames))
    return invalid_argument("frames: must be in 1.." + std::to_string(kMaxPathFrames) + ", got " +
                            std::to_string(spec.frames));
  // A key-frame file places its own cameras: the step does not apply to it.
  if (!keyframe_file && (!std::isfinite(spec.step_degrees) || std::abs(spec.step_degrees) > 360.0))
    return invalid_argument("step_degrees: degrees per frame must be in [-360, 360], got " +
                            num(spec.step_degrees));
  if (spec.turns != 0.0) {
    if (k != "orbit" && k != "zoom")
      return invalid_argument("turns: applies to the orbit and zoom paths, not to " +
                              std::string(keyframe_file ? "a key-frame file" : k));
    if (!std::isfinite(spec.turns) || std::abs(spec.turns) > 1000.0)
      return invalid_argument("turns: must be a number in [-1000, 1000], got " + num(spec.turns));
    if (spec.frames_given && spec.step_given)
      return invalid_argument("turns: give frames or step, not both (the other follows)");
    if (!spec.frames_given) {
      if (spec.step_degrees == 0.0)
        return invalid_argument("turns: the step must not be 0 when it sets the frame count");
      const double frames = std::round(360.0 * std::abs(spec.turns) / std::abs(spec.step_degrees));
      if (!(frames >= 1.0 && frames <= kMaxPathFrames))
        return invalid_argument("turns: " + num(spec.turns) + " turns of " +
                                num(std::abs(spec.step_degrees)) + " degrees make " + num(frames) +
                                " frames, outside 1.." + std::to_string(kMaxPathFrames));
    }
  }
  return Status::Ok();
}

PathSpec resolve_turns(const PathSpec& spec) {
  if (spec.turns == 0.0) return spec;
  PathSpec r = spec;
  if (!spec.frames_given)
    r.frames =
        static_cast<int>(std::round(360.0 * std::abs(spec.turns) / std::abs(spec.step_degrees)));
  // Frame `frames` would be frame 0 again: the turns close, and a loop of the frames is seamless.
  r.step_degrees = 360.0 * spec.turns / r.frames;
  return r;
}

StatusOr<std::vector<Camera>> make_camera_path(const PathSpec& given, const Aabb& bounds, int width,
                                               int height) {
  IBRAC_CHECK(width > 0 && height > 0);
  IBRAC_RETURN_IF_ERROR(check_path_spec(given));
  if (!is_builtin_path(given.kind)) return keyframe_path(given, width, height);
  const PathSpec spec = resolve_turns(given);

  const Framing f = default_framing(bounds, width, height);
  std::vector<Camera> cameras;
  cameras.reserve(spec.frames);
  // swing: the period (frames) that makes the step at the middle of the arc, where the
  // azimuth moves fastest (A * 2 pi / P per frame), about step_degrees.
  double swing_period = 0.0;
  if (spec.kind == "swing" && spec.step_degrees != 0.0) {
    swing_period =
        std::round(2.0 * std::numbers::pi * kSwingAmplitudeDegrees / std::abs(spec.step_degrees));
    swing_period = std::max(swing_period, 4.0);
  }
  for (int i = 0; i < spec.frames; ++i) {
    double azimuth = i * spec.step_degrees;
    double distance = f.distance;
    if (spec.kind == "zoom" && spec.frames > 1) {
      distance = f.distance * (1.0 - (1.0 - kZoomFinalScale) * double(i) / (spec.frames - 1));
    } else if (spec.kind == "swing") {
      azimuth = 0.0;
      if (swing_period > 0.0) {
        const double sign = spec.step_degrees < 0 ? -1.0 : 1.0;
        azimuth = sign * kSwingAmplitudeDegrees *
                  std::sin(2.0 * std::numbers::pi * double(i) / swing_period);
      }
    }
    cameras.push_back(orbit_camera(f.center, distance, azimuth, kDefaultElevationDegrees, f.focal,
                                   width, height));
  }
  return cameras;
}

StatusOr<Camera> parse_camera(const std::string& text, int width, int height) {
  const std::string what = "camera";
  // Parts of the text are quoted in error messages, which must stay one line.
  for (const char ch : text) {
    const unsigned char u = static_cast<unsigned char>(ch);
    if ((u < 0x20 && u != '\t') || u == 0x7f)
      return invalid_argument(what + ": contains a control character (expected " +
                              "\"eye=X,Y,Z;target=X,Y,Z[;up=X,Y,Z][;fov=DEG]\")");
  }
  bool has_eye = false, has_target = false, has_up = false, has_fov = false;
  Vec3 eye, target, up{0, 1, 0};
  double fov = kDefaultFovDegrees;
  for (const std::string& raw : split(text, ';')) {
    const std::string part = trim(raw);
    if (part.empty()) continue;
    const size_t eq = part.find('=');
    if (eq == std::string::npos)
      return invalid_argument(what + ": '" + part + "' is not KEY=VALUE (expected " +
                              "\"eye=X,Y,Z;target=X,Y,Z[;up=X,Y,Z][;fov=DEG]\")");
    const std::string key = trim(part.substr(0, eq)), value = trim(part.substr(eq + 1));
    if (key == "fov") {
      if (has_fov) return invalid_argument(what + ": fov given twice");
      has_fov = true;
      if (!parse_double(value, &fov))
        return invalid_argument(what + ": fov '" + value + "' is not a finite number");
      continue;
    }
    Vec3* target_vec = nullptr;
    bool* seen = nullptr;
    if (key == "eye") {
      target_vec = &eye, seen = &has_eye;
    } else if (key == "target") {
      target_vec = &target, seen = &has_target;
    } else if (key == "up") {
      target_vec = &up, seen = &has_up;
    } else {
      return invalid_argument(what + ": unknown key '" + key + "' (expected eye, target, up, fov)");
    }
    if (*seen) return invalid_argument(what + ": " + key + " given twice");
    *seen = true;
    const std::vector<std::string> xyz = split(value, ',');
    double v[3];
    if (xyz.size() != 3)
      return invalid_argument(what + ": " + key + " needs three numbers X,Y,Z, got '" + value +
                              "'");
    for (int i = 0; i < 3; ++i) {
      if (!parse_double(trim(xyz[i]), &v[i]))
        return invalid_argument(what + ": " + key + " has '" + trim(xyz[i]) +
                                "', which is not a finite number");
    }
    *target_vec = Vec3{v[0], v[1], v[2]};
  }
  if (!has_eye) return invalid_argument(what + ": missing eye=X,Y,Z");
  if (!has_target) return invalid_argument(what + ": missing target=X,Y,Z");
  return make_camera(eye, target, up, fov, width, height, what);
}

}  // namespace ibrac
