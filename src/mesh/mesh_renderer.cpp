// The mesh model renderer: Embree 3 BVH, Whitted-style shading (mesh_scene.h).
//
// Thread safety: after init() the device, the scene and every array are only read.
// rtcIntersect1/rtcOccluded1 on a committed scene may run from any number of threads, each with
// its own RTCIntersectContext. No per-thread or per-call state exists, so render_pixel gives the
// same bits whichever thread runs it and in whatever order.
#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <numbers>
#include <sstream>
#include <utility>

#include "base/check.h"
#include "mesh/mesh_scene.h"

namespace ibrac {
namespace {

constexpr Vec3 kHorizonGlow{0.30, 0.32, 0.36};
constexpr int kMaxBounces = 8;      // caps a user's --max-bounces; each level adds rays
constexpr double kCreaseCos = 0.5;  // faces more than 60 degrees apart do not share a normal
constexpr size_t kMaxSmoothedDegree = 1024;  // beyond this a vertex's corners stay flat

uint64_t mix64(uint64_t z) {
  z += 0x9e3779b97f4a7c15ull;
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

uint64_t bits_of(double v) {
  uint64_t u;
  std::memcpy(&u, &v, sizeof u);
  return u;
}

// The camera's exact numbers, so that two cameras that differ anywhere get unrelated samples.
uint64_t camera_hash(const Camera& c) {
  uint64_t h = mix64((static_cast<uint64_t>(static_cast<uint32_t>(c.width)) << 32) |
                     static_cast<uint32_t>(c.height));
  const double values[] = {c.position.x, c.position.y, c.position.z, c.right.x, c.right.y,
                           c.right.z,    c.up.x,       c.up.y,       c.up.z,    c.forward.x,
                           c.forward.y,  c.forward.z,  c.focal};
  for (double v : values) h = mix64(h ^ bits_of(v));
  return h;
}

double unit_from_bits(uint64_t u) {
  return static_cast<double>(u >> 11) * 0x1.0p-53;
}

double radical_inverse2(uint32_t i) {
  i = (i << 16) | (i >> 16);
  i = ((i & 0x00ff00ffu) << 8) | ((i & 0xff00ff00u) >> 8);
  i = ((i & 0x0f0f0f0fu) << 4) | ((i & 0xf0f0f0f0u) >> 4);
  i = ((i & 0x33333333u) << 2) | ((i & 0xccccccccu) >> 2);
  i = ((i & 0x55555555u) << 1) | ((i & 0xaaaaaaaau) >> 1);
  return static_cast<double>(i) * 0x1.0p-32;
}

// Orthonormal tangents of a unit vector (Duff et al. 2017, branch on the sign only).
void tangent_frame(const Vec3& n, Vec3* t, Vec3* b) {
  const double s = n.z >= 0 ? 1.0 : -1.0;
  const double a = -1.0 / (s + n.z);
  const double c = n.x * n.y * a;
  *t = Vec3(1 + s * n.x * n.x * a, s * c, -s * n.x);
  *b = Vec3(c, s + n.y * n.y * a, -n.y);
}

// Linear up to 0.8, then an exponential shoulder towards 1 with matching slope: mid tones keep
// their color, highlights compress instead of clipping. Then the sRGB curve.
uint8_t encode_channel(double x) {
  if (!(x > 0)) return 0;  // also NaN
  if (x > 0.8) x = 0.8 + 0.2 * (1 - std::exp(-(x - 0.8) / 0.2));
  const double s = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
  return static_cast<uint8_t>(std::clamp(std::floor(s * 255 + 0.5), 0.0, 255.0));
}

Rgb8 encode_color(const Vec3& c) {
  return {encode_channel(c.x), encode_channel(c.y), encode_channel(c.z)};
}

// The linear light of an 8-bit sRGB value (the inverse of encode_channel below its shoulder):
// what a ray that misses adds to an anti-aliased pixel's average.
double decode_channel(uint8_t v) {
  const double s = v / 255.0;
  return s <= 0.04045 ? s / 12.92 : std::pow((s + 0.055) / 1.055, 2.4);
}

struct Hit {
  bool found = false;
  double t = 0;
  uint32_t prim = 0;
  float u = 0, v = 0;
};

// The per-pixel ambient-occlusion pattern: a Hammersley set rotated per pixel
// (Cranley-Patterson), the rotation drawn from the pixel's seed.
struct AoPattern {
  double shift_u = 0, shift_v = 0;
};

class EmbreeMeshRenderer;

// What a clipped query hands its filter: Embree passes the filter a pointer to `base`, the
// first member, so the filter finds the renderer and the region beside it.
struct ClipContext {
  RTCIntersectContext base;
  const EmbreeMeshRenderer* renderer;
  const ClipRegion* clip;
};

class EmbreeMeshRenderer final : public ModelRenderer,
                                 public std::enable_shared_from_this<EmbreeMeshRenderer> {
 public:
  EmbreeMeshRenderer() = default;
  EmbreeMeshRenderer(const EmbreeMeshRenderer&) = delete;
  EmbreeMeshRenderer& operator=(const EmbreeMeshRenderer&) = delete;
  ~EmbreeMeshRenderer() override {
    if (scene_) rtcReleaseScene(scene_);
    if (device_) rtcReleaseDevice(device_);
  }

  Status init(MeshScene scene, const MeshSettings& settings);

  Aabb bounds() const override { return bounds_; }
  Aabb framing_bounds() const override { return frame_model_ ? model_bounds_ : bounds_; }
  Rgb8 background() const override { return background_; }
  RenderSample render_pixel(const Camera& camera, int x, int y) const override {
    return render_clipped(camera, x, y, ClipRegion());
  }
  std::string describe() const override;
  ClipSettings clip() const override { return {}; }
  StatusOr<std::shared_ptr<const ModelRenderer>> with_clip(const ClipSettings& clip) const override;

  // render_pixel() with the hits outside `clip` skipped (ClippedMeshRenderer).
  RenderSample render_clipped(const Camera& camera, int x, int y, const ClipRegion& clip) const;
  // A pixel none of whose rays met a surface: the background, with the depth of the nearest
  // surface a ray `silhouette_margin` pixels away meets, if any (MeshSettings).
  RenderSample silhouette_margin_sample(const Camera& camera, int x, int y,
                                        const ClipRegion& clip) const;
  // One ray of pixel (x, y): its linear radiance and view depth if it hits. `index` is the
  // ray's number in the pixel, which seeds its ambient-occlusion pattern.
  struct SubSample {
    bool hit = false;
    Vec3 radiance;
    double t = 0;
    bool view_dependent = false;  // its view-dependent part reaches the threshold (MeshSettings)
  };
  SubSample trace_sample(const Camera& camera, const Vec3& d, int x, int y, int index,
                         const ClipRegion& clip) const;
  // The bounds of the model without its ground: what clip fractions refer to.
  const Aabb& model_bounds() const { return model_bounds_; }
  // Embree's filter for clipped queries: rejects hits on triangles of the model (not the
  // ground) whose hit point lies outside the region.
  static void clip_filter(const RTCFilterFunctionNArguments* args);

 private:
  Status build_arrays(const MeshScene& scene);
  void build_normals();
  Status build_bvh();

  Hit intersect(const Vec3& o, const Vec3& d, double t_far, const ClipRegion& clip) const;
  bool occluded(const Vec3& o, const Vec3& d, double t_far, const ClipRegion& clip) const;
  // A context for one query: with the clip filter when the region cuts anything.
  ClipContext context_for(const ClipRegion& clip) const;
  Vec3 vertex(uint32_t i) const {
    return {vertices_[3 * i], vertices_[3 * i + 1], vertices_[3 * i + 2]};
  }
  // Radiance arriving along the ray o + t*d from the surface `hit`.
  // The lights of one pixel: the scene's, or the camera's headlight.
  struct LightSet {
    const PointLight* begin;
    const PointLight* end;
  };
  // `view_part`, if given, receives the largest channel of the radiance's view-dependent part:
  // the specular terms and what a mirror reflects of other surfaces (MeshSettings).
  Vec3 shade(const Vec3& o, const Vec3& d, const Hit& hit, int bounces_left, const AoPattern* ao,
             LightSet lights, const ClipRegion& clip, double* view_part = nullptr) const;
  // `hit_surface`, if given, says whether the ray met a surface (else it saw the environment).
  Vec3 trace(const Vec3& o, const Vec3& d, int bounces_left, LightSet lights,
             const ClipRegion& clip, bool* hit_surface = nullptr) const;
  // What a reflected ray that leaves the scene sees: a sky brighter towards the horizon over
  // the background color, so that mirrors show shape instead of a flat dark color. Primary
  // rays that miss still get exactly the background color.
  Vec3 environment(const Vec3& d) const {
    const double up = d.y / length(d);
    if (up <= 0) return background_linear_ * 0.8;
    const double w = 1 - std::sqrt(up);
    return background_linear_ + kHorizonGlow * (0.3 + 0.7 * w * w);
  }
  double ambient_visibility(const Vec3& p, const Vec3& ng, const Vec3& ns, const AoPattern& ao,
                            const ClipRegion& clip) const;

  MeshSettings settings_;
  RTCDevice device_ = nullptr;
  RTCScene scene_ = nullptr;
  std::vector<float> vertices_;        // xyz per vertex, plus the padding Embree reads
  std::vector<uint32_t> indices_;      // 3 per triangle
  std::vector<float> corner_normals_;  // 9 per triangle: unit shading normal per corner
  std::vector<uint16_t> material_of_triangle_;
  std::vector<Material> materials_;
  std::vector<PointLight> lights_;
  Vec3 ambient_;
  Rgb8 background_;
  Vec3 background_linear_;  // background_ in linear light (anti-aliasing)
  Aabb bounds_;
  Aabb model_bounds_;
  uint32_t ground_begin_ = 0, ground_end_ = 0;
  bool frame_model_ = false;
  double offset_ = 0;     // secondary rays start this far off the surface
  double ao_length_ = 0;  // world length of ambient-occlusion rays
};

Status EmbreeMeshRenderer::init(MeshScene scene, const MeshSettings& settings) {
  settings_ = settings;
  settings_.max_bounces = std::clamp(settings_.max_bounces, 0, kMaxBounces);
  settings_.ao_samples = std::clamp(settings_.ao_samples, 0, 4096);
  settings_.samples_per_pixel = std::clamp(settings_.samples_per_pixel, 1, kMaxSamplesPerPixel);
  if (!(settings_.silhouette_margin >= 0)) settings_.silhouette_margin = 0;  // also NaN
  settings_.silhouette_margin = std::min(settings_.silhouette_margin, kMaxSilhouetteMargin);
  IBRAC_RETURN_IF_ERROR(build_arrays(scene));
  ground_begin_ = std::min(scene.ground_begin, scene.ground_end);
  ground_end_ = scene.ground_end;
  frame_model_ = scene.frame_model;
  for (size_t t = 0; t < indices_.size() / 3; ++t) {
    if (t >= ground_begin_ && t < ground_end_) continue;
    for (int k = 0; k < 3; ++k) model_bounds_.extend(vertex(indices_[3 * t + k]));
  }
  if (model_bounds_.empty()) model_bounds_ = bounds_;
  build_normals();
  IBRAC_RETURN_IF_ERROR(build_bvh());
  lights_ = scene.lights.empty() ? default_lights(bounds_) : std::move(scene.lights);
  ambient_ = scene.ambient;
  background_ = scene.background;
  background_linear_ = {decode_channel(background_.r), decode_channel(background_.g),
                        decode_channel(background_.b)};
  // Embree stores floats: a hit point is off its plane by a few ulps of the coordinates'
  // magnitude, so the offset scales with the largest coordinate, not with the scene size.
  const Vec3 far = vmax(vmax(bounds_.lo * -1.0, bounds_.hi), Vec3(0, 0, 0));
  offset_ = 1e-5 * (std::max({far.x, far.y, far.z}) + bounds_.radius());
  ao_length_ = std::max(0.0, settings_.ao_radius) * bounds_.radius();
  return Status::Ok();
}

Status EmbreeMeshRenderer::build_arrays(const MeshScene& scene) {
  const TriangleMesh& mesh = scene.mesh;
  if (mesh.triangles.empty()) return invalid_argument("mesh has no triangles");
  if (mesh.positions.size() >= 0xffffffffu || mesh.triangles.size() >= 0x7fffffffu)
    return limit_exceeded("mesh has too many vertices or triangles for Embree");
  if (!mesh.material_of_triangle.empty() &&
      mesh.material_of_triangle.size() != mesh.triangles.size())
    return invalid_argument("material_of_triangle has " +
                            std::to_string(mesh.material_of_triangle.size()) + " entries for " +
                            std::to_string(mesh.triangles.size()) + " triangles");
  materials_ = mesh.materials.empty() ? std::vector<Material>{Material{}} : mesh.materials;
  for (size_t i = 0; i < materials_.size(); ++i) {
    const Material& m = materials_[i];
    if (!std::isfinite(m.albedo.x) || !std::isfinite(m.albedo.y) || !std::isfinite(m.albedo.z) ||
        !std::isfinite(m.specular) || !std::isfinite(m.shininess) || !std::isfinite(m.mirror))
      return invalid_argument("material " + std::to_string(i) + " has a non-finite value");
    materials_[i].mirror = std::clamp(m.mirror, 0.0, 1.0);
  }
  vertices_.assign(3 * mesh.positions.size() + 1, 0.0f);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Vec3& p = mesh.positions[i];
    for (int a = 0; a < 3; ++a) {
      const float f = static_cast<float>(p[a]);
      if (!std::isfinite(p[a]) || !std::isfinite(f))
        return invalid_argument("vertex " + std::to_string(i) + " has a non-finite coordinate");
      vertices_[3 * i + a] = f;
    }
  }
  indices_.resize(3 * mesh.triangles.size());
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = mesh.triangles[t][k];
      if (v >= mesh.positions.size())
        return invalid_argument("triangle " + std::to_string(t) + " uses vertex " +
                                std::to_string(v) + " of " + std::to_string(mesh.positions.size()));
      indices_[3 * t + k] = v;
    }
  }
  material_of_triangle_ = mesh.material_of_triangle;
  for (size_t t = 0; t < material_of_triangle_.size(); ++t) {
    if (material_of_triangle_[t] >= materials_.size())
      return invalid_argument("triangle " + std::to_string(t) + " uses material " +
                              std::to_string(material_of_triangle_[t]) + " of " +
                              std::to_string(materials_.size()));
  }
  // Bounds of the float vertices Embree intersects, so that every hit lies inside them.
  for (uint32_t v : indices_) bounds_.extend(vertex(v));
  return Status::Ok();
}

// Per-corner shading normals: a corner averages, weighted by their angle at the vertex, the
// normals of the faces around its vertex that lie within the crease angle of its own face.
// Smooth surfaces shade smoothly, CAD edges stay sharp, and inconsistently wound neighbours
// (normals about 180 degrees apart) do not cancel each other.
void EmbreeMeshRenderer::build_normals() {
  const size_t nt = indices_.size() / 3;
  const size_t nv = (vertices_.size() - 1) / 3;
  std::vector<Vec3> face(nt);
  std::vector<double> angle(3 * nt, 0.0);
  for (size_t t = 0; t < nt; ++t) {
    const Vec3 p[3] = {vertex(indices_[3 * t]), vertex(indices_[3 * t + 1]),
                       vertex(indices_[3 * t + 2])};
    const Vec3 n = cross(p[1] - p[0], p[2] - p[0]);
    const double len = length(n);
    face[t] = len > 0 ? n / len : Vec3(0, 0, 0);
    for (int k = 0; k < 3; ++k) {
      const Vec3 e1 = p[(k + 1) % 3] - p[k], e2 = p[(k + 2) % 3] - p[k];
      const double l1 = length(e1), l2 = length(e2);
      if (l1 > 0 && l2 > 0)
        angle[3 * t + k] = std::acos(std::clamp(dot(e1, e2) / (l1 * l2), -1.0, 1.0));
    }
  }
  std::vector<uint32_t> start(nv + 1, 0);
  for (uint32_t v : indices_) ++start[v + 1];
  for (size_t i = 0; i < nv; ++i) start[i + 1] += start[i];
  std::vector<uint32_t> corners(indices_.size());
  {
    std::vector<uint32_t> fill(start.begin(), start.end() - 1);
    for (size_t c = 0; c < indices_.size(); ++c)
      corners[fill[indices_[c]]++] = static_cast<uint32_t>(c);
  }
  corner_normals_.assign(9 * nt, 0.0f);
  for (size_t c = 0; c < indices_.size(); ++c) {
    const size_t t = c / 3;
    const uint32_t v = indices_[c];
    Vec3 n = face[t];
    if (start[v + 1] - start[v] <= kMaxSmoothedDegree) {
      Vec3 sum(0, 0, 0);
      for (uint32_t i = start[v]; i < start[v + 1]; ++i) {
        const uint32_t other = corners[i];
        const Vec3& fo = face[other / 3];
        if (dot(fo, face[t]) >= kCreaseCos) sum += fo * angle[other];
      }
      const double len = length(sum);
      if (len > 0) n = sum / len;
    }
    corner_normals_[3 * c] = static_cast<float>(n.x);
    corner_normals_[3 * c + 1] = static_cast<float>(n.y);
    corner_normals_[3 * c + 2] = static_cast<float>(n.z);
  }
}

Status EmbreeMeshRenderer::build_bvh() {
  device_ = rtcNewDevice("verbose=0");
  if (!device_) return Status(StatusCode::kInternal, "Embree: cannot create a device");
  scene_ = rtcNewScene(device_);
  // Robust: no cracks between neighbouring triangles. Context filters: clipped queries bring
  // their own filter (ClipContext); the others pass none and cost nothing more.
  rtcSetSceneFlags(scene_, RTC_SCENE_FLAG_ROBUST | RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION);
  rtcSetSceneBuildQuality(scene_, RTC_BUILD_QUALITY_HIGH);
  RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, vertices_.data(),
                             0, 3 * sizeof(float), (vertices_.size() - 1) / 3);
  rtcSetSharedGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, indices_.data(), 0,
                             3 * sizeof(uint32_t), indices_.size() / 3);
  rtcSetGeometryBuildQuality(geom, RTC_BUILD_QUALITY_HIGH);
  rtcCommitGeometry(geom);
  rtcAttachGeometry(scene_, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(scene_);
  const RTCError err = rtcGetDeviceError(device_);
  if (err != RTC_ERROR_NONE)
    return Status(StatusCode::kInternal,
                  "Embree: building the BVH failed (error " + std::to_string(err) + ")");
  return Status::Ok();
}

ClipContext EmbreeMeshRenderer::context_for(const ClipRegion& clip) const {
  ClipContext c;
  rtcInitIntersectContext(&c.base);
  c.renderer = this;
  c.clip = &clip;
  if (clip.active()) c.base.filter = &EmbreeMeshRenderer::clip_filter;
  return c;
}

void EmbreeMeshRenderer::clip_filter(const RTCFilterFunctionNArguments* args) {
  const auto* c = reinterpret_cast<const ClipContext*>(args->context);
  const EmbreeMeshRenderer& r = *c->renderer;
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] != -1) continue;
    const uint32_t prim = RTCHitN_primID(args->hit, args->N, i);
    if (prim >= r.ground_begin_ && prim < r.ground_end_) continue;
    // The hit point from the triangle itself (barycentric), not from the ray's float origin.
    const double u = RTCHitN_u(args->hit, args->N, i), v = RTCHitN_v(args->hit, args->N, i);
    const uint32_t* tri = &r.indices_[3 * prim];
    const Vec3 p = r.vertex(tri[0]) * (1 - u - v) + r.vertex(tri[1]) * u + r.vertex(tri[2]) * v;
    if (!c->clip->keeps(p)) args->valid[i] = 0;
  }
}

// The model clipped (render/clip.h): EmbreeMeshRenderer's BVH and arrays, shared, with a
// region its queries skip hits outside of.
class ClippedMeshRenderer final : public ModelRenderer {
 public:
  ClippedMeshRenderer(std::shared_ptr<const EmbreeMeshRenderer> base, const ClipSettings& clip)
      : base_(std::move(base)), clip_(clip), region_(clip, base_->model_bounds()) {}
  Aabb bounds() const override { return base_->bounds(); }
  Aabb framing_bounds() const override { return base_->framing_bounds(); }
  Rgb8 background() const override { return base_->background(); }
  RenderSample render_pixel(const Camera& camera, int x, int y) const override {
    return base_->render_clipped(camera, x, y, region_);
  }
  std::string describe() const override { return base_->describe() + ", clip " + clip_text(clip_); }
  ClipSettings clip() const override { return clip_; }
  StatusOr<std::shared_ptr<const ModelRenderer>> with_clip(
      const ClipSettings& clip) const override {
    return base_->with_clip(clip);
  }

 private:
  std::shared_ptr<const EmbreeMeshRenderer> base_;
  ClipSettings clip_;
  ClipRegion region_;
};

StatusOr<std::shared_ptr<const ModelRenderer>> EmbreeMeshRenderer::with_clip(
    const ClipSettings& clip) const {
  IBRAC_RETURN_IF_ERROR(check_clip(clip).with_context("clip"));
  std::shared_ptr<const EmbreeMeshRenderer> self = shared_from_this();
  if (!clip.any()) return std::shared_ptr<const ModelRenderer>(std::move(self));
  return std::shared_ptr<const ModelRenderer>(
      std::make_shared<ClippedMeshRenderer>(std::move(self), clip));
}

Hit EmbreeMeshRenderer::intersect(const Vec3& o, const Vec3& d, double t_far,
                                  const ClipRegion& clip) const {
  ClipContext c = context_for(clip);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(o.x);
  rh.ray.org_y = static_cast<float>(o.y);
  rh.ray.org_z = static_cast<float>(o.z);
  rh.ray.dir_x = static_cast<float>(d.x);
  rh.ray.dir_y = static_cast<float>(d.y);
  rh.ray.dir_z = static_cast<float>(d.z);
  rh.ray.tnear = 0.0f;
  rh.ray.tfar = static_cast<float>(t_far);
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xffffffffu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(scene_, &c.base, &rh);
  Hit hit;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return hit;
  hit.found = true;
  hit.prim = rh.hit.primID;
  hit.u = rh.hit.u;
  hit.v = rh.hit.v;
  hit.t = rh.ray.tfar;
  // Embree's t carries the float rounding of the ray's origin; the same plane intersected in
  // double from the exact origin gives the depth to ~1e-12. Grazing hits keep Embree's value.
  const Vec3 p0 = vertex(indices_[3 * hit.prim]);
  const Vec3 n =
      cross(vertex(indices_[3 * hit.prim + 1]) - p0, vertex(indices_[3 * hit.prim + 2]) - p0);
  const double denom = dot(d, n);
  if (denom != 0) {
    const double t = dot(p0 - o, n) / denom;
    if (std::isfinite(t) && std::abs(t - hit.t) <= 1e-3 * hit.t + 1e-6 * offset_) hit.t = t;
  }
  return hit;
}

bool EmbreeMeshRenderer::occluded(const Vec3& o, const Vec3& d, double t_far,
                                  const ClipRegion& clip) const {
  ClipContext c = context_for(clip);
  RTCRay ray;
  ray.org_x = static_cast<float>(o.x);
  ray.org_y = static_cast<float>(o.y);
  ray.org_z = static_cast<float>(o.z);
  ray.dir_x = static_cast<float>(d.x);
  ray.dir_y = static_cast<float>(d.y);
  ray.dir_z = static_cast<float>(d.z);
  ray.tnear = 0.0f;
  ray.tfar = static_cast<float>(t_far);
  ray.time = 0.0f;
  ray.mask = 0xffffffffu;
  ray.id = 0;
  ray.flags = 0;
  rtcOccluded1(scene_, &c.base, &ray);
  return ray.tfar < 0;  // Embree sets tfar to -inf on a hit
}

double EmbreeMeshRenderer::ambient_visibility(const Vec3& p, const Vec3& ng, const Vec3& ns,
                                              const AoPattern& ao, const ClipRegion& clip) const {
  Vec3 t, b;
  tangent_frame(ns, &t, &b);
  const int n = settings_.ao_samples;
  int open = 0;
  for (int i = 0; i < n; ++i) {
    double u = (i + 0.5) / n + ao.shift_u;
    double v = radical_inverse2(static_cast<uint32_t>(i)) + ao.shift_v;
    u -= std::floor(u);
    v -= std::floor(v);
    // Cosine-weighted hemisphere around the shading normal (Malley's method).
    const double r = std::sqrt(u), phi = 2 * std::numbers::pi * v;
    Vec3 dir =
        t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + ns * std::sqrt(std::max(0.0, 1 - u));
    // A direction below the true surface would hit the triangle it starts on: mirror it up.
    const double below = dot(dir, ng);
    if (below <= 0) dir = dir - ng * (2 * below);
    if (!occluded(p, dir, ao_length_, clip)) ++open;
  }
  return static_cast<double>(open) / n;
}

Vec3 EmbreeMeshRenderer::trace(const Vec3& o, const Vec3& d, int bounces_left, LightSet lights,
                               const ClipRegion& clip, bool* hit_surface) const {
  const Hit hit = intersect(o, d, std::numeric_limits<double>::infinity(), clip);
  if (hit_surface) *hit_surface = hit.found;
  if (!hit.found) return environment(d);
  return shade(o, d, hit, bounces_left, nullptr, lights, clip);
}

Vec3 EmbreeMeshRenderer::shade(const Vec3& o, const Vec3& d, const Hit& hit, int bounces_left,
                               const AoPattern* ao, LightSet lights, const ClipRegion& clip,
                               double* view_part) const {
  const uint32_t* tri = &indices_[3 * hit.prim];
  const Vec3 p0 = vertex(tri[0]);
  Vec3 ng = normalize(cross(vertex(tri[1]) - p0, vertex(tri[2]) - p0));
  const double w1 = hit.u, w2 = hit.v, w0 = 1 - w1 - w2;
  const float* cn = &corner_normals_[9 * hit.prim];
  Vec3 ns = Vec3(cn[0], cn[1], cn[2]) * w0 + Vec3(cn[3], cn[4], cn[5]) * w1 +
            Vec3(cn[6], cn[7], cn[8]) * w2;
  const double ns_len = length(ns);
  ns = ns_len > 0 ? ns / ns_len : ng;
  const Vec3 dn = normalize(d);
  // Two-sided: both normals face the viewer. A shading normal that still faces away (at a
  // silhouette of a coarse mesh) would light the back side: fall back to the true normal.
  if (dot(ng, dn) > 0) {
    ng = -ng;
    ns = -ns;
  }
  if (dot(ns, dn) >= 0) ns = ng;

  const Material& m =
      materials_[material_of_triangle_.empty() ? 0 : material_of_triangle_[hit.prim]];
  const Vec3 hit_point = o + d * hit.t;
  const Vec3 p = hit_point + ng * offset_;  // origin of secondary rays
  const Vec3 view = -dn;

  double visibility = 1.0;
  if (ao && settings_.ao_samples > 0 && ao_length_ > 0)
    visibility = ambient_visibility(p, ng, ns, *ao, clip);
  Vec3 color = mul(m.albedo, ambient_) * visibility;
  Vec3 specular_part(0, 0, 0);
  for (const PointLight* light_it = lights.begin; light_it != lights.end; ++light_it) {
    const PointLight& light = *light_it;
    const Vec3 to_light = light.position - hit_point;
    const double dist = length(to_light);
    if (!(dist > 0)) continue;
    const Vec3 l = to_light / dist;
    const double ndotl = dot(ns, l);
    if (ndotl <= 0 || dot(ng, l) <= 0) continue;
    if (settings_.shadows && occluded(p, l, dist, clip)) continue;
    const Vec3 h = normalize(l + view);
    const double spec = m.specular * std::pow(std::max(0.0, dot(ns, h)), m.shininess);
    color += mul(light.intensity, m.albedo * ndotl + Vec3(spec, spec, spec));
    if (view_part) specular_part += light.intensity * spec;
  }
  Vec3 reflected_part(0, 0, 0);
  if (m.mirror > 0 && bounces_left > 0) {
    Vec3 r = dn - ns * (2 * dot(dn, ns));
    if (dot(r, ng) <= 0) r = dn - ng * (2 * dot(dn, ng));
    bool reflects_surface = false;
    const Vec3 reflected =
        trace(p, r, bounces_left - 1, lights, clip, view_part ? &reflects_surface : nullptr);
    color = color * (1 - m.mirror) + reflected * m.mirror;
    specular_part = specular_part * (1 - m.mirror);
    // The sky changes slowly with the direction and warps well; another surface's mirror image
    // moves over the mirror as the view moves.
    if (reflects_surface) reflected_part = reflected * m.mirror;
  }
  if (view_part) {
    const Vec3 v = specular_part + reflected_part;
    *view_part = std::max({v.x, v.y, v.z});
  }
  return color;
}

// Where sample i of n lies in pixel (x, y), in image coordinates: a Hammersley set (i / n
// across, the radical inverse of i down, each offset by half a cell) inside the pixel for the
// box filter; for the tent filter the same set warped through the tent's inverse distribution,
// so that the samples spread over the pixel's 2x2 neighbourhood, denser at its center.
std::pair<double, double> sample_place(const MeshSettings& settings, int x, int y, int i) {
  const int n = settings.samples_per_pixel;
  const double u = (i + 0.5) / n;
  double v = radical_inverse2(static_cast<uint32_t>(i)) + 0.5 / n;
  if (v >= 1) v -= 1;
  if (settings.pixel_filter == PixelFilter::kBox) return {x + u, y + v};
  const auto tent = [](double q) {
    return q < 0.5 ? std::sqrt(2 * q) - 1 : 1 - std::sqrt(2 * (1 - q));
  };
  return {x + 0.5 + tent(u), y + 0.5 + tent(v)};
}

RenderSample EmbreeMeshRenderer::render_clipped(const Camera& camera, int x, int y,
                                                const ClipRegion& clip) const {
  if (settings_.samples_per_pixel <= 1) {
    // One ray through the pixel's center: the renderer as it always was, bit for bit.
    const SubSample s = trace_sample(camera, camera.pixel_ray(x, y), x, y, 0, clip);
    if (!s.hit) return silhouette_margin_sample(camera, x, y, clip);
    return {encode_color(s.radiance), static_cast<float>(s.t), s.view_dependent};
  }
  // Anti-aliasing: n rays at fixed places (sample_place), their radiance averaged in linear
  // light in sample order, so the result is the same on every thread. The depth is the
  // nearest sample's: a pixel on a silhouette warps with the surface in front.
  const int n = settings_.samples_per_pixel;
  Vec3 sum(0, 0, 0);
  int hits = 0;
  bool view_dependent = false;  // any sample's: a warp would get that part of the pixel wrong
  double nearest = std::numeric_limits<double>::infinity(), farthest = 0;
  for (int i = 0; i < n; ++i) {
    const auto [px, py] = sample_place(settings_, x, y, i);
    const Vec3 d = camera.ray_direction(px, py);
    const SubSample s = trace_sample(camera, d, x, y, i, clip);
    if (s.hit) {
      ++hits;
      view_dependent = view_dependent || s.view_dependent;
      nearest = std::min(nearest, s.t);
      farthest = std::max(farthest, s.t);
      sum = sum + s.radiance;
    } else {
      sum = sum + background_linear_;
    }
  }
  if (hits == 0) return silhouette_margin_sample(camera, x, y, clip);
  if (settings_.mark_silhouettes &&
      (hits < n || farthest - nearest > kSilhouetteDepthSpread * nearest))
    view_dependent = true;
  return {encode_color(sum * (1.0 / n)), static_cast<float>(nearest), view_dependent};
}

RenderSample EmbreeMeshRenderer::silhouette_margin_sample(const Camera& camera, int x, int y,
                                                          const ClipRegion& clip) const {
  const double m = settings_.silhouette_margin;
  if (!(m > 0)) return {background_, kBackgroundDepth};
  // Eight rays at `m` pixels from the center, across, down and diagonally; only their nearest
  // surface is wanted, so each later ray stops at the nearest found.
  const double offsets[8][2] = {{m, 0}, {-m, 0}, {0, m},  {0, -m},
                                {m, m}, {-m, m}, {m, -m}, {-m, -m}};
  double t = std::numeric_limits<double>::infinity();
  for (const auto& o : offsets) {
    const Hit h =
        intersect(camera.position, camera.ray_direction(x + 0.5 + o[0], y + 0.5 + o[1]), t, clip);
    if (h.found) t = std::min(t, h.t);
  }
  if (!std::isfinite(t)) return {background_, kBackgroundDepth};
  return {background_, static_cast<float>(t), settings_.mark_silhouettes};
}

EmbreeMeshRenderer::SubSample EmbreeMeshRenderer::trace_sample(const Camera& camera, const Vec3& d,
                                                               int x, int y, int index,
                                                               const ClipRegion& clip) const {
  // d is unnormalized (dot(d, forward) == 1): Embree's t is then the view depth.
  const Hit hit = intersect(camera.position, d, std::numeric_limits<double>::infinity(), clip);
  if (!hit.found) return {};
  AoPattern ao;
  if (settings_.ao_samples > 0) {
    uint64_t seed =
        mix64(camera_hash(camera) ^ mix64((static_cast<uint64_t>(static_cast<uint32_t>(y)) << 32) |
                                          static_cast<uint32_t>(x)));
    if (index > 0) seed = mix64(seed ^ static_cast<uint64_t>(index));  // each sample its own
    ao.shift_u = unit_from_bits(seed);
    ao.shift_v = unit_from_bits(mix64(seed));
  }
  LightSet lights{lights_.data(), lights_.data() + lights_.size()};
  PointLight head;
  if (settings_.headlight) {
    // Above and left of the eye, a fifth of the scene's radius away: shadows fall just behind
    // and right of what the camera sees.
    const double r = std::max(bounds_.radius(), 1e-9);
    head.position = camera.position + (camera.up * 0.2 - camera.right * 0.2) * r;
    head.intensity = Vec3(1.0, 0.97, 0.92);
    lights = {&head, &head + 1};
  }
  const bool mark = settings_.view_dependent_threshold > 0;
  double view_part = 0;
  const Vec3 radiance = shade(camera.position, d, hit, settings_.max_bounces, &ao, lights, clip,
                              mark ? &view_part : nullptr);
  return {true, radiance, hit.t, mark && view_part >= settings_.view_dependent_threshold};
}

std::string EmbreeMeshRenderer::describe() const {
  std::ostringstream s;
  s << "mesh " << indices_.size() / 3 << " triangles, " << (vertices_.size() - 1) / 3
    << " vertices, " << materials_.size() << " materials, " << lights_.size() << " lights, shadows "
    << (settings_.shadows ? "on" : "off") << ", bounces " << settings_.max_bounces << ", ao "
    << settings_.ao_samples;
  if (settings_.ao_samples > 0) s << " (radius " << settings_.ao_radius << ")";
  if (settings_.headlight) s << ", headlight";
  if (settings_.samples_per_pixel > 1)
    s << ", " << settings_.samples_per_pixel << " samples per pixel"
      << (settings_.pixel_filter == PixelFilter::kTent ? " (tent)" : "");
  if (settings_.silhouette_margin > 0) s << ", silhouette margin " << settings_.silhouette_margin;
  if (settings_.mark_silhouettes) s << ", outlines marked";
  if (settings_.view_dependent_threshold > 0)
    s << ", view-dependent above " << settings_.view_dependent_threshold;
  return s.str();
}

}  // namespace

std::vector<PointLight> default_lights(const Aabb& bounds) {
  const Vec3 c = bounds.empty() ? Vec3(0, 0, 0) : bounds.center();
  const double r = bounds.empty() ? 1.0 : std::max(bounds.radius(), 1e-9);
  // Key light high at the front left, fill lower at the right: shadows fall back and right,
  // where a camera in front sees them.
  return {PointLight{c + Vec3(-1.0, 1.45, 0.9) * r, Vec3(0.92, 0.86, 0.78)},
          PointLight{c + Vec3(1.6, 1.0, 0.6) * r, Vec3(0.22, 0.25, 0.32)}};
}

StatusOr<std::shared_ptr<const ModelRenderer>> make_mesh_renderer(MeshScene scene,
                                                                  const MeshSettings& settings) {
  IBRAC_RETURN_IF_ERROR(check_clip(settings.clip).with_context("clip"));
  auto renderer = std::make_shared<EmbreeMeshRenderer>();
  IBRAC_RETURN_IF_ERROR(renderer->init(std::move(scene), settings));
  std::shared_ptr<const EmbreeMeshRenderer> base = std::move(renderer);
  if (!settings.clip.any()) return std::shared_ptr<const ModelRenderer>(std::move(base));
  return base->with_clip(settings.clip);
}

}  // namespace ibrac
