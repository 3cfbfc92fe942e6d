#include "server/protocol.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <nlohmann/json.hpp>

#include "base/orbit_view.h"
#include "base/text.h"
#include "base/version.h"
#include "encoder/frame_stats_writer.h"
#include "scene/camera_path.h"
#include "server/access.h"

namespace ibrac::server {
namespace {

using nlohmann::json;

// Ids are integers a JavaScript number holds exactly.
constexpr int64_t kMaxId = (int64_t{1} << 53) - 1;

// Scene radius as camera_path.cpp frames it: a degenerate box counts as the unit sphere.
double radius_of(const Aabb& bounds) {
  const double r = bounds.empty() ? 1.0 : bounds.radius();
  return r > 0 && std::isfinite(r) ? r : 1.0;
}

Vec3 center_of(const Aabb& bounds) {
  return bounds.empty() ? Vec3{} : bounds.center();
}

// Reads a required finite number; JSON strings, booleans, null or overflowing literals are
// errors (nlohmann already refuses 1e400 at parse time).
Status get_number(const json& obj, const char* key, double* out) {
  const auto it = obj.find(key);
  if (it == obj.end()) return invalid_argument(std::string("'") + key + "' is missing");
  if (!it->is_number()) return invalid_argument(std::string("'") + key + "' must be a number");
  const double v = it->get<double>();
  if (!std::isfinite(v)) return invalid_argument(std::string("'") + key + "' is not finite");
  *out = v;
  return Status::Ok();
}

Status get_optional_number(const json& obj, const char* key, double* out) {
  if (!obj.contains(key)) return Status::Ok();
  return get_number(obj, key, out);
}

Status parse_id(const json& obj, std::optional<int64_t>* out) {
  out->reset();
  const auto it = obj.find("id");
  if (it == obj.end() || it->is_null()) return Status::Ok();
  if (!it->is_number_integer())
    return invalid_argument("'id' must be an integer 0.." + std::to_string(kMaxId));
  // is_number_integer covers signed and unsigned; both fit int64 only when in range.
  if (it->is_number_unsigned() ? it->get<uint64_t>() > static_cast<uint64_t>(kMaxId)
                               : (it->get<int64_t>() < 0 || it->get<int64_t>() > kMaxId))
    return invalid_argument("'id' must be an integer 0.." + std::to_string(kMaxId));
  *out = it->get<int64_t>();
  return Status::Ok();
}

Status parse_view(const json& obj, OrbitView* v) {
  IBRAC_RETURN_IF_ERROR(get_number(obj, "azimuth", &v->azimuth));
  IBRAC_RETURN_IF_ERROR(get_number(obj, "elevation", &v->elevation));
  IBRAC_RETURN_IF_ERROR(get_number(obj, "distance", &v->distance));
  const auto t = obj.find("target");
  if (t == obj.end()) return invalid_argument("'target' is missing");
  if (!t->is_array() || t->size() != 3)
    return invalid_argument("'target' must be an array of 3 numbers");
  double xyz[3];
  for (size_t i = 0; i < 3; ++i) {
    const json& e = (*t)[i];
    if (!e.is_number()) return invalid_argument("'target' must be an array of 3 numbers");
    xyz[i] = e.get<double>();
    if (!std::isfinite(xyz[i])) return invalid_argument("'target' is not finite");
  }
  v->target = {xyz[0], xyz[1], xyz[2]};
  v->fov = 40;
  IBRAC_RETURN_IF_ERROR(get_optional_number(obj, "fov", &v->fov));
  if (std::abs(v->azimuth) > kMaxAbsAzimuth)
    return invalid_argument("'azimuth' must be within +-" + number_text(kMaxAbsAzimuth) +
                            " degrees");
  if (std::abs(v->elevation) > kMaxElevation)
    return invalid_argument("'elevation' must be within +-" + number_text(kMaxElevation) +
                            " degrees");
  if (!(v->distance > 0)) return invalid_argument("'distance' must be positive");
  if (!(v->fov >= kMinFov && v->fov <= kMaxFov))
    return invalid_argument("'fov' must be " + number_text(kMinFov) + ".." + number_text(kMaxFov) +
                            " degrees");
  return Status::Ok();
}

// Section 4.3: {"points": [[value, r, g, b, a], ...], "gradient": [lo, hi] | null, "name"}.
Status parse_transfer_function(const json& obj, TransferFunction* out) {
  const auto p = obj.find("points");
  if (p == obj.end()) return invalid_argument("'points' is missing");
  if (!p->is_array() || p->empty() || p->size() > kMaxTfPoints)
    return invalid_argument("'points' must be an array of 1.." + std::to_string(kMaxTfPoints) +
                            " points");
  std::vector<TfPoint> points;
  for (size_t i = 0; i < p->size(); ++i) {
    const json& e = (*p)[i];
    const std::string where = "'points'[" + std::to_string(i) + "]";
    if (!e.is_array() || e.size() != 5)
      return invalid_argument(where + " must be an array of 5 numbers [value, r, g, b, a]");
    double f[5];
    for (size_t k = 0; k < 5; ++k) {
      if (!e[k].is_number()) return invalid_argument(where + " must hold numbers only");
      f[k] = e[k].get<double>();
      if (!(f[k] >= 0 && f[k] <= 1))
        return invalid_argument(where + "[" + std::to_string(k) + "] must be in [0, 1], got " +
                                number_text(f[k]));
    }
    if (!points.empty() && f[0] < points.back().value)
      return invalid_argument(where + ": value " + number_text(f[0]) + " is below the previous " +
                              number_text(points.back().value) + " (values must not decrease)");
    points.push_back({f[0], f[1], f[2], f[3], f[4]});
  }
  std::string name = "page";
  if (const auto n = obj.find("name"); n != obj.end() && !n->is_null()) {
    if (!n->is_string() || n->get_ref<const std::string&>().size() > kMaxTfNameBytes)
      return invalid_argument("'name' must be a string of at most " +
                              std::to_string(kMaxTfNameBytes) + " bytes");
    name = n->get<std::string>();
  }
  IBRAC_ASSIGN_OR_RETURN(*out, TransferFunction::from_points(name, std::move(points)));
  if (const auto g = obj.find("gradient"); g != obj.end() && !g->is_null()) {
    if (!g->is_array() || g->size() != 2 || !(*g)[0].is_number() || !(*g)[1].is_number())
      return invalid_argument("'gradient' must be null or an array of 2 numbers [lo, hi]");
    const double lo = (*g)[0].get<double>(), hi = (*g)[1].get<double>();
    if (!(lo >= 0 && hi > lo && hi <= 1))
      return invalid_argument("'gradient' must satisfy 0 <= lo < hi <= 1, got [" + number_text(lo) +
                              ", " + number_text(hi) + "]");
    IBRAC_RETURN_IF_ERROR(out->set_gradient_ramp(lo, hi));
  }
  return Status::Ok();
}

// Section 4.4: {"box": [x0, y0, z0, x1, y1, z1] | null, "plane": [nx, ny, nz, d] | null}.
Status parse_clip(const json& obj, ClipSettings* out) {
  *out = ClipSettings{};
  const auto numbers = [&obj](const char* key, size_t n, double* v, bool* given) {
    *given = false;
    const auto it = obj.find(key);
    if (it == obj.end() || it->is_null()) return Status::Ok();
    const Status bad = invalid_argument(std::string("'") + key + "' must be null or an array of " +
                                        std::to_string(n) + " numbers");
    if (!it->is_array() || it->size() != n) return bad;
    for (size_t i = 0; i < n; ++i) {
      if (!(*it)[i].is_number()) return bad;
      v[i] = (*it)[i].get<double>();
    }
    *given = true;
    return Status::Ok();
  };
  double b[6], p[4];
  IBRAC_RETURN_IF_ERROR(numbers("box", 6, b, &out->box));
  IBRAC_RETURN_IF_ERROR(numbers("plane", 4, p, &out->plane));
  if (out->box) {
    out->box_lo = {b[0], b[1], b[2]};
    out->box_hi = {b[3], b[4], b[5]};
  }
  if (out->plane) {
    out->normal = {p[0], p[1], p[2]};
    out->offset = p[3];
  }
  return check_clip(*out);
}

json clip_json(const ClipSettings& c) {
  const auto vec = [](const Vec3& v) { return json{v.x, v.y, v.z}; };
  json box = nullptr, plane = nullptr;
  if (c.box) {
    box = vec(c.box_lo);
    for (const double v : {c.box_hi.x, c.box_hi.y, c.box_hi.z}) box.push_back(v);
  }
  if (c.plane) {
    plane = vec(c.normal);
    plane.push_back(c.offset);
  }
  return json{{"box", box}, {"plane", plane}};
}

json tf_json(const TransferFunction& tf) {
  json points = json::array();
  for (const TfPoint& p : tf.points()) points.push_back({p.value, p.r, p.g, p.b, p.a});
  json gradient = tf.has_gradient_ramp() ? json{tf.gradient_lo(), tf.gradient_hi()} : json(nullptr);
  return json{{"name", tf.name()}, {"points", points}, {"gradient", gradient}};
}

json view_json(const OrbitView& v) {
  return json{{"azimuth", v.azimuth},
              {"elevation", v.elevation},
              {"distance", v.distance},
              {"target", {v.target.x, v.target.y, v.target.z}},
              {"fov", v.fov}};
}

json id_json(std::optional<int64_t> id) {
  return id ? json(*id) : json(nullptr);
}

// Strings that came from the network or from files may be invalid UTF-8: replace, never throw.
std::string dump(const json& j) {
  return j.dump(-1, ' ', false, json::error_handler_t::replace);
}

const char* kind_name(FrameKind k) {
  switch (k) {
    case FrameKind::kDerived:
      return "derived";
    case FrameKind::kExact:
      return "exact";
    case FrameKind::kVideo:
      return "video";
  }
  return "?";
}

std::optional<Transport> transport_by_name(std::string_view name) {
  for (Transport t : {Transport::kIbrac, Transport::kAv1, Transport::kVp9, Transport::kH264})
    if (name == transport_name(t)) return t;
  return std::nullopt;
}

// Statistics need no 17 digits; short numbers keep the per-frame text small next to a P-frame
// record of a kilobyte or two. Dividing by the power of ten (not multiplying by its inverse)
// gives the double nearest to the decimal, which prints short.
double rounded(double v, double scale) {
  return std::round(v * scale) / scale;
}

// The sink of encoder/frame_stats_writer.h for a JSON message: the same keys and decimals as the
// CLI's --stats lines.
struct JsonStats {
  json& j;
  void add_uint(std::string_view key, uint64_t v) { j[std::string(key)] = v; }
  void add_real(std::string_view key, double v, int decimals) {
    j[std::string(key)] = rounded(v, std::pow(10.0, decimals));
  }
  void add_text(std::string_view key, std::string_view text) {
    j[std::string(key)] = std::string(text);
  }
  void add_bool(std::string_view key, bool v) { j[std::string(key)] = v; }
  void add_null(std::string_view key) { j[std::string(key)] = nullptr; }
};

}  // namespace

const char* transport_name(Transport t) {
  switch (t) {
    case Transport::kIbrac:
      return "ibrac";
    case Transport::kAv1:
      return "av1";
    case Transport::kVp9:
      return "vp9";
    case Transport::kH264:
      return "h264";
  }
  return "?";
}

StatusOr<std::vector<Transport>> parse_transport_option(std::string_view value) {
  if (value == "auto")
    return std::vector<Transport>{Transport::kAv1, Transport::kVp9, Transport::kH264};
  const std::optional<Transport> t = transport_by_name(value);
  if (!t)
    return invalid_argument("--transport: expected auto, av1, vp9, h264 or ibrac, got '" +
                            std::string(value) + "'");
  if (*t == Transport::kIbrac) return std::vector<Transport>{};
  return std::vector<Transport>{*t};
}

std::vector<Transport> client_decoders(std::string_view target) {
  std::vector<Transport> out;
  // Only "decoders" means anything in the query (section 2.1).
  const std::optional<std::string_view> decoders = query_value(target, "decoders");
  if (!decoders) return out;
  std::string_view list = *decoders;
  while (!list.empty() && out.size() < 8) {
    const size_t comma = list.find(',');
    const std::string_view name = list.substr(0, comma);
    list = comma == std::string_view::npos ? std::string_view{} : list.substr(comma + 1);
    const std::optional<Transport> t = transport_by_name(name);
    if (t && *t != Transport::kIbrac && std::find(out.begin(), out.end(), *t) == out.end())
      out.push_back(*t);
  }
  return out;
}

Transport choose_transport(const std::vector<Transport>& allowed,
                           const std::vector<Transport>& decodable) {
  for (Transport t : decodable)
    if (std::find(allowed.begin(), allowed.end(), t) != allowed.end()) return t;
  return Transport::kIbrac;
}

OrbitView default_view(const Aabb& bounds, int width, int height) {
  const Camera c = default_camera(bounds, width, height);
  OrbitView v;
  v.azimuth = 0;
  v.elevation = kDefaultElevationDegrees;
  v.target = center_of(bounds);
  v.distance = length(c.position - v.target);
  v.fov = kDefaultFovDegrees;
  return v;
}

Status check_view(const OrbitView& view, const Aabb& bounds) {
  const double r = radius_of(bounds);
  if (!(view.distance >= 1e-3 * r && view.distance <= 1e3 * r))
    return invalid_argument("'distance' must be within 0.001..1000 times the scene radius (" +
                            number_text(r) + "), got " + number_text(view.distance));
  if (!(length(view.target - center_of(bounds)) <= 100 * r))
    return invalid_argument("'target' must lie within 100 scene radii of the scene's center");
  return Status::Ok();
}

StatusOr<Camera> orbit_camera(const OrbitView& view, int width, int height) {
  // base/orbit_view.h, not libm: the WebAssembly decoder computes the same camera bit for bit
  // from the view the page sent, and runs R_I for it before the frame arrives (issue 10).
  const Camera c = orbit_view_camera(view.azimuth, view.elevation, view.distance, view.target,
                                     view.fov, width, height);
  // make_camera's checks (finite, eye and target apart, fov in range, not looking along +y).
  IBRAC_RETURN_IF_ERROR(
      make_camera(c.position, view.target, Vec3{0, 1, 0}, view.fov, width, height, "camera")
          .status());
  return c;
}

Status parse_client_message(std::string_view text, ClientMessage* out) {
  *out = ClientMessage{};
  if (text.size() > kMaxClientMessageBytes)
    return invalid_argument("message of " + std::to_string(text.size()) +
                            " bytes exceeds the limit of " +
                            std::to_string(kMaxClientMessageBytes));
  json j;
  try {
    j = json::parse(text.begin(), text.end());
  } catch (const json::exception& e) {
    // e.what() names the byte position ("parse error at line 1, column 7: ...").
    return invalid_argument(std::string("malformed JSON: ") + e.what());
  }
  if (!j.is_object()) return invalid_argument("a message must be a JSON object");
  IBRAC_RETURN_IF_ERROR(parse_id(j, &out->id));
  const auto t = j.find("type");
  if (t == j.end() || !t->is_string()) return invalid_argument("'type' must be a string");
  const std::string& type = t->get_ref<const std::string&>();
  if (type == "camera") {
    out->type = ClientMessageType::kCamera;
    return parse_view(j, &out->view).with_context("camera");
  }
  if (type == "tolerance") {
    out->type = ClientMessageType::kTolerance;
    IBRAC_RETURN_IF_ERROR(get_number(j, "value", &out->tolerance).with_context("tolerance"));
    if (!(out->tolerance > 0 && out->tolerance <= 1))
      return invalid_argument("tolerance: 'value' must be in (0, 1], got " +
                              number_text(out->tolerance));
    return Status::Ok();
  }
  if (type == "scene") {
    out->type = ClientMessageType::kScene;
    const auto n = j.find("name");
    if (n == j.end() || !n->is_string()) return invalid_argument("scene: 'name' must be a string");
    out->scene = n->get<std::string>();
    return Status::Ok();
  }
  if (type == "reset") {
    out->type = ClientMessageType::kReset;
    return Status::Ok();
  }
  if (type == "keyframe") {
    out->type = ClientMessageType::kKeyframe;
    return Status::Ok();
  }
  if (type == "quality") {
    out->type = ClientMessageType::kQuality;
    const auto c = j.find("crf");
    if (c == j.end() || !c->is_number_integer() || c->get<int64_t>() < 0 || c->get<int64_t>() > 63)
      return invalid_argument("quality: 'crf' must be an integer 0..63");
    out->crf = static_cast<int>(c->get<int64_t>());
    return Status::Ok();
  }
  if (type == "transfer_function") {
    out->type = ClientMessageType::kTransferFunction;
    return parse_transfer_function(j, &out->tf).with_context("transfer_function");
  }
  if (type == "clip") {
    out->type = ClientMessageType::kClip;
    return parse_clip(j, &out->clip).with_context("clip");
  }
  if (type == "slice") {
    out->type = ClientMessageType::kSlice;
    const auto o = j.find("orientation");
    const std::optional<SliceOrientation> orientation =
        o != j.end() && o->is_string() ? parse_slice_orientation(o->get_ref<const std::string&>())
                                       : std::nullopt;
    if (!orientation)
      return invalid_argument(
          "slice: 'orientation' must be \"axial\", \"coronal\" or \"sagittal\"");
    out->slice = *orientation;
    const auto p = j.find("position");
    if (p == j.end() || !p->is_number_integer() || p->get<int64_t>() < 0 ||
        p->get<int64_t>() > 65535)
      return invalid_argument("slice: 'position' must be an integer 0..65535");
    out->slice_position = static_cast<int>(p->get<int64_t>());
    return Status::Ok();
  }
  return invalid_argument(
      "unknown message type (expected camera, tolerance, scene, reset, keyframe, quality, "
      "transfer_function, clip or slice)");
}

std::string scene_display_name(const std::string& name) {
  const size_t slash = name.find_last_of("/\\");
  return slash == std::string::npos || slash + 1 == name.size() ? name : name.substr(slash + 1);
}

std::string hello_message(const std::vector<SceneInfo>& scenes, int width, int height,
                          bool binary_frame_header, bool hash_after) {
  json list = json::array();
  for (const SceneInfo& s : scenes) {
    // Two files of one name in different folders keep their paths, so the menu tells them apart.
    std::string display = scene_display_name(s.name);
    for (const SceneInfo& o : scenes)
      if (&o != &s && scene_display_name(o.name) == display) display = s.name;
    list.push_back({{"name", s.name}, {"display", display}, {"description", s.description}});
  }
  // The presets the page's editor starts from; "auto" depends on the data, so it is the
  // stream's own transfer function, not listed here.
  json presets = json::array();
  for (const std::string& name : TransferFunction::preset_names()) {
    StatusOr<TransferFunction> tf = TransferFunction::preset(name);
    if (!tf.ok()) continue;
    json p = tf_json(*tf);
    p["description"] = TransferFunction::preset_description(name);
    presets.push_back(std::move(p));
  }
  return dump(json{{"type", "hello"},
                   {"protocol", kProtocolVersion},
                   {"server", std::string("ibrac ") + kIbracVersion},
                   {"width", width},
                   {"height", height},
                   {"scenes", list},
                   {"tf_presets", presets},
                   {"frame_header", binary_frame_header ? "binary" : "json"},
                   {"frame_hash", hash_after ? "after" : "header"},
                   {"max_message_bytes", kMaxClientMessageBytes}});
}

std::string stream_message(const StreamInfo& s) {
  json j{{"type", "stream"},
         {"id", id_json(s.id)},
         {"transport", transport_name(s.transport)},
         {"scene", s.scene},
         {"scene_index", s.scene_index},
         {"width", s.width},
         {"height", s.height},
         {"tolerance", s.config.tolerance},
         {"max_residual", s.config.max_residual},
         {"max_angle", s.config.max_angle},
         {"iframe_interval", s.config.iframe_interval},
         {"derived_references", s.config.derived_references},
         {"bounds",
          {{"lo", {s.bounds.lo.x, s.bounds.lo.y, s.bounds.lo.z}},
           {"hi", {s.bounds.hi.x, s.bounds.hi.y, s.bounds.hi.z}}}},
         {"default_view", view_json(s.default_view)}};
  j["clip"] = clip_json(s.clip);
  if (s.tf) j["transfer_function"] = tf_json(*s.tf);
  if (s.histogram) {
    // Counts are integers; as JSON integers they stay short.
    json h = json::array();
    for (double c : *s.histogram) h.push_back(static_cast<uint64_t>(c));
    j["histogram"] = std::move(h);
  }
  if (s.volume_json) j["volume"] = json::parse(*s.volume_json);
  if (s.transport != Transport::kIbrac) {
    j["codec"] = s.codec;
    j["crf"] = s.crf;
    j["max_bitrate"] = s.max_bitrate;
  }
  return dump(j);
}

std::string frame_message(const FrameInfo& f) {
  json j{{"type", "frame"},
         {"id", id_json(f.id)},
         {"hash", f.hash},
         {"kind", kind_name(f.kind)},
         {"view", view_json(f.view)}};
  JsonStats stats{j};
  write_frame_stats(f.stats, f.rendered_fraction, stats, "frame_type");
  if (f.kind == FrameKind::kVideo) {
    stats.add_bool("key", f.key);
    stats.add_uint("depth_bytes", f.depth_bytes);
    stats.add_real("video_encode_ms", f.video_encode_ms, kMsDecimals);
    j["eye"] = {f.eye.x, f.eye.y, f.eye.z};  // exact: JSON numbers round-trip doubles
  }
  return dump(j);
}

std::string error_message(std::optional<int64_t> id, const std::string& message) {
  return dump(json{{"type", "error"}, {"id", id_json(id)}, {"message", message}});
}

}  // namespace ibrac::server
