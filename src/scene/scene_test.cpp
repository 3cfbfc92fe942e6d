#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <string>

#include "base/up_axis.h"
#include "fileio/file_reader.h"
#include "scene/camera_path.h"
#include "scene/render_settings.h"
#include "scene/scene.h"

namespace ibrac {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

Aabb test_box() {
  Aabb b;
  b.extend(Vec3{-1, 0, 2});
  b.extend(Vec3{3, 1.5, 4});
  return b;
}

std::string temp_file(const std::string& name, const std::string& text) {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("ibrac_scene_test_" + std::to_string(::getpid()) + "_" + name))
                               .string();
  std::ofstream(path) << text;
  return path;
}

// Horizontal angle (degrees) of the eye around the vertical axis through c, from +z to +x.
double azimuth_of(const Camera& cam, const Vec3& c) {
  const Vec3 d = cam.position - c;
  return std::atan2(d.x, d.z) / kDeg;
}

TEST(RenderSettings, Presets) {
  const RenderSettings fast = settings_for_quality(Quality::kFast);
  EXPECT_EQ(fast.quality, Quality::kFast);
  EXPECT_EQ(fast.volume.step_voxels, 1.0);
  EXPECT_TRUE(fast.volume.shading);
  EXPECT_EQ(fast.mesh.ao_samples, 0);
  EXPECT_EQ(fast.mesh.max_bounces, 0);
  EXPECT_TRUE(fast.mesh.shadows);
  const RenderSettings high = settings_for_quality(Quality::kHigh);
  EXPECT_EQ(high.volume.step_voxels, 0.5);
  EXPECT_EQ(high.mesh.ao_samples, 16);
  EXPECT_EQ(high.mesh.max_bounces, 1);
  EXPECT_TRUE(high.mesh.shadows);
}

TEST(DefaultCamera, LooksAtTheCenterFromTheFrontAndAbove) {
  const Aabb box = test_box();
  const Camera c = default_camera(box, 320, 200);
  const Vec3 to_center = box.center() - c.position;
  EXPECT_NEAR(dot(normalize(to_center), c.forward), 1.0, 1e-12);
  EXPECT_GT(c.position.z, box.center().z);
  EXPECT_NEAR(std::asin((c.position.y - box.center().y) / length(to_center)) / kDeg, 15.0, 1e-9);
  EXPECT_NEAR(dot(c.up, Vec3(0, 1, 0)), std::cos(15 * kDeg), 1e-12);
  EXPECT_NEAR(dot(c.right, c.forward), 0.0, 1e-12);
  // Vertical field of view 40 degrees.
  EXPECT_NEAR(2 * std::atan(0.5 * c.height / c.focal) / kDeg, 40.0, 1e-9);
  // Closer than the distance at which the bounding sphere fits, yet the box fits (next test).
  EXPECT_LT(length(to_center) * std::sin(20 * kDeg), 1.05 * box.radius());
  EXPECT_GT(length(to_center), box.radius());
}

TEST(DefaultCamera, EveryCornerIsInsideTheImage) {
  const Aabb box = test_box();
  for (auto [w, h] : {std::pair{320, 200}, std::pair{100, 400}, std::pair{64, 64}}) {
    const Camera c = default_camera(box, w, h);
    for (int i = 0; i < 8; ++i) {
      const Vec3 p{(i & 1) ? box.hi.x : box.lo.x, (i & 2) ? box.hi.y : box.lo.y,
                   (i & 4) ? box.hi.z : box.lo.z};
      const Vec3 v = c.to_view(p);
      const double u = 0.5 * w + c.focal * v.x / v.z, vv = 0.5 * h - c.focal * v.y / v.z;
      EXPECT_GT(v.z, 0);
      EXPECT_GE(u, 0);
      EXPECT_LE(u, w);
      EXPECT_GE(vv, 0);
      EXPECT_LE(vv, h);
    }
  }
}

TEST(DefaultCamera, EmptyBoundsStillGiveACamera) {
  const Camera c = default_camera(Aabb{}, 16, 16);
  EXPECT_TRUE(std::isfinite(c.position.z));
  EXPECT_GT(c.position.z, 0);
}

TEST(CameraPath, OrbitStartsAtTheDefaultCamera) {
  const Aabb box = test_box();
  auto path = make_camera_path(PathSpec{}, box, 96, 64);
  ASSERT_TRUE(path.ok()) << path.status().message();
  ASSERT_EQ(path->size(), 60u);
  EXPECT_TRUE((*path)[0] == default_camera(box, 96, 64));
}

TEST(CameraPath, OrbitKeepsDistanceAndTurnsByTheStep) {
  const Aabb box = test_box();
  PathSpec spec;
  spec.frames = 40;
  spec.step_degrees = 3.5;
  auto path = make_camera_path(spec, box, 64, 64);
  ASSERT_TRUE(path.ok());
  const Vec3 c = box.center();
  const double d0 = length((*path)[0].position - c);
  for (size_t i = 1; i < path->size(); ++i) {
    const Camera& a = (*path)[i - 1];
    const Camera& b = (*path)[i];
    EXPECT_NEAR(length(b.position - c), d0, 1e-9 * d0);
    EXPECT_NEAR(b.position.y, a.position.y, 1e-9 * d0);  // same elevation
    // Angle between successive eye vectors projected onto the horizontal plane.
    Vec3 ea = a.position - c, eb = b.position - c;
    ea.y = eb.y = 0;
    const double angle = std::acos(std::min(1.0, dot(normalize(ea), normalize(eb)))) / kDeg;
    EXPECT_NEAR(angle, 3.5, 1e-6);
    EXPECT_GT(cross(ea, eb).y, 0);  // always the same way round: from +z towards +x
    EXPECT_NEAR(dot(normalize(c - b.position), b.forward), 1.0, 1e-12);
  }
}

TEST(CameraPath, ZoomMovesInMonotonically) {
  const Aabb box = test_box();
  PathSpec spec;
  spec.kind = "zoom";
  spec.frames = 25;
  auto path = make_camera_path(spec, box, 64, 64);
  ASSERT_TRUE(path.ok());
  const Vec3 c = box.center();
  const double d0 = length((*path)[0].position - c);
  EXPECT_TRUE((*path)[0] == default_camera(box, 64, 64));
  for (size_t i = 1; i < path->size(); ++i)
    EXPECT_LT(length((*path)[i].position - c), length((*path)[i - 1].position - c));
  EXPECT_NEAR(length(path->back().position - c), 0.55 * d0, 1e-9 * d0);
  EXPECT_NEAR(azimuth_of((*path)[10], c), 20.0, 1e-9);
}

TEST(CameraPath, SwingStaysWithinTheArc) {
  const Aabb box = test_box();
  PathSpec spec;
  spec.kind = "swing";
  spec.frames = 200;
  auto path = make_camera_path(spec, box, 64, 64);
  ASSERT_TRUE(path.ok());
  const Vec3 c = box.center();
  double lo = 0, hi = 0;
  for (const Camera& cam : *path) {
    lo = std::min(lo, azimuth_of(cam, c));
    hi = std::max(hi, azimuth_of(cam, c));
  }
  EXPECT_NEAR(hi, 30.0, 0.1);
  EXPECT_NEAR(lo, -30.0, 0.1);
  const double middle_step = azimuth_of((*path)[1], c) - azimuth_of((*path)[0], c);
  EXPECT_NEAR(middle_step, 2.0, 0.05);
}

TEST(CameraPath, RejectsBadSpecs) {
  const Aabb box = test_box();
  PathSpec spec;
  spec.kind = "spiral";
  auto r = make_camera_path(spec, box, 8, 8);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("kind: unknown path 'spiral'", 0), 0u);
  spec.kind = "orbit";
  spec.frames = 0;
  EXPECT_FALSE(make_camera_path(spec, box, 8, 8).ok());
  spec.frames = 3;
  spec.step_degrees = std::nan("");
  r = make_camera_path(spec, box, 8, 8);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message().rfind("step_degrees:", 0), 0u);
  spec.kind = "/nonexistent/path.json";
  r = make_camera_path(spec, box, 8, 8);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(), "/nonexistent/path.json: no such file");
}

TEST(KeyframePath, InterpolatesLinearly) {
  const std::string file = temp_file("good.json", R"({"fov": 30, "keyframes": [
    {"frame": 0, "eye": [0, 0, 10], "target": [0, 0, 0]},
    {"frame": 4, "eye": [4, 0, 10], "target": [4, 0, 0], "up": [0, 1, 0]}]})");
  PathSpec spec;
  spec.kind = file;
  auto path = make_camera_path(spec, Aabb{}, 64, 48);
  ASSERT_TRUE(path.ok()) << path.status().message();
  ASSERT_EQ(path->size(), 5u);
  EXPECT_EQ((*path)[0].position, Vec3(0, 0, 10));
  EXPECT_EQ((*path)[1].position, Vec3(1, 0, 10));
  EXPECT_EQ((*path)[4].position, Vec3(4, 0, 10));
  EXPECT_EQ((*path)[2].forward, Vec3(0, 0, -1));
  EXPECT_NEAR(2 * std::atan(0.5 * 48 / (*path)[0].focal) / kDeg, 30.0, 1e-9);
  // --frames overrides the count; after the last key frame the camera holds still.
  spec.frames = 7;
  spec.frames_given = true;
  path = make_camera_path(spec, Aabb{}, 64, 48);
  ASSERT_TRUE(path.ok());
  ASSERT_EQ(path->size(), 7u);
  EXPECT_EQ((*path)[6].position, Vec3(4, 0, 10));
  std::filesystem::remove(file);
}

TEST(KeyframePath, KeyFramesAroundOneTargetInterpolateOnTheArc) {
  // A quarter turn from +z to +x at distance 5 around (1, 2, 3), then moving in to distance 2.5.
  const std::string file = temp_file("arc.json", R"({"keyframes": [
    {"frame": 0, "eye": [1, 2, 8], "target": [1, 2, 3]},
    {"frame": 10, "eye": [6, 2, 3], "target": [1, 2, 3]},
    {"frame": 20, "eye": [3.5, 2, 3], "target": [1, 2, 3]}]})");
  PathSpec spec;
  spec.kind = file;
  auto path = make_camera_path(spec, Aabb{}, 32, 32);
  ASSERT_TRUE(path.ok()) << path.status().message();
  ASSERT_EQ(path->size(), 21u);
  const Vec3 target{1, 2, 3};
  for (int i = 0; i <= 10; ++i) {
    const Camera& c = (*path)[i];
    EXPECT_NEAR(length(c.position - target), 5.0, 1e-12) << "frame " << i;
    EXPECT_NEAR(azimuth_of(c, target), 9.0 * i, 1e-9) << "frame " << i;
    EXPECT_NEAR(c.position.y, 2.0, 1e-12);
  }
  EXPECT_NEAR((*path)[5].position.x, 1 + 5 * std::sin(45 * kDeg), 1e-12);
  // The same direction at another distance: a straight line, the distance linear.
  EXPECT_NEAR(length((*path)[15].position - target), 3.75, 1e-12);
  EXPECT_NEAR(azimuth_of((*path)[15], target), 90.0, 1e-9);
  std::filesystem::remove(file);
}

TEST(KeyframePath, OppositeEyesAreRefusedNamingTheKeyFrame) {
  const std::string file = temp_file("opposite.json", R"({"keyframes": [
    {"frame": 0, "eye": [0, 0, 4], "target": [0, 0, 0]},
    {"frame": 8, "eye": [0, 0, -2], "target": [0, 0, 0]}]})");
  PathSpec spec;
  spec.kind = file;
  auto path = make_camera_path(spec, Aabb{}, 8, 8);
  ASSERT_FALSE(path.ok());
  EXPECT_EQ(
      path.status().message().rfind(file + ": key frame 1: the eye is on the opposite side", 0), 0u)
      << path.status().message();
  std::filesystem::remove(file);
}

TEST(CameraPath, TurnsMakeFullTurns) {
  const Aabb box = test_box();
  const Vec3 c = box.center();
  PathSpec spec;
  spec.turns = 1;  // at the default step of 2 degrees: 180 frames
  auto path = make_camera_path(spec, box, 32, 32);
  ASSERT_TRUE(path.ok()) << path.status().message();
  ASSERT_EQ(path->size(), 180u);
  EXPECT_NEAR(azimuth_of((*path)[90], c), 180.0, 1e-9);
  EXPECT_NEAR(azimuth_of((*path)[179], c), -2.0, 1e-9);
  // With the frames given the step follows: 2 turns in 36 frames are 20 degrees a frame.
  spec.turns = 2;
  spec.frames = 36;
  spec.frames_given = true;
  path = make_camera_path(spec, box, 32, 32);
  ASSERT_TRUE(path.ok());
  ASSERT_EQ(path->size(), 36u);
  EXPECT_NEAR(azimuth_of((*path)[1], c), 20.0, 1e-9);
  EXPECT_EQ(resolve_turns(spec).step_degrees, 20.0);
  // Negative turns go the other way; a step that does not divide the turn is adjusted.
  spec = PathSpec{};
  spec.turns = -0.5;
  spec.step_degrees = 7;
  spec.step_given = true;
  EXPECT_EQ(resolve_turns(spec).frames, 26);
  EXPECT_NEAR(resolve_turns(spec).step_degrees, -180.0 / 26, 1e-12);
  // Errors name the field.
  spec.frames_given = true;
  EXPECT_EQ(check_path_spec(spec).message().rfind("turns: give frames or step, not both", 0), 0u);
  spec = PathSpec{};
  spec.kind = "swing";
  spec.turns = 1;
  EXPECT_EQ(check_path_spec(spec).message().rfind("turns: applies to the orbit and zoom", 0), 0u);
}

TEST(KeyframePath, BrokenFilesNameTheFileAndKeyFrame) {
  const struct {
    const char* name;
    const char* text;
    const char* expect;  // after "FILE: "
  } cases[] = {
      {"syntax", R"({"keyframes": [)", "not valid JSON"},
      {"nan", R"({"keyframes": [{"frame": 0, "eye": [NaN, 0, 1], "target": [0, 0, 0]}]})",
       "not valid JSON"},
      {"notobject", R"([1, 2])", "expected a JSON object"},
      {"empty", R"({"keyframes": []})", "\"keyframes\" must be a non-empty array"},
      {"unknown", R"({"fovv": 3, "keyframes": []})", "unknown key \"fovv\""},
      // An escaped newline in a key stays escaped: the error is one line (fuzz_keyframes).
      {"newline", R"({"fo\nv": 3, "keyframes": []})", "unknown key \"fo\\nv\""},
      {"fov", R"({"fov": 200, "keyframes": [{"frame": 0, "eye": [0, 0, 1], "target": [0, 0, 0]}]})",
       "\"fov\" must be in (1, 179)"},
      {"missing", R"({"keyframes": [{"frame": 0, "eye": [0, 0, 1], "target": [0, 0, 0]},
                                    {"frame": 3, "target": [0, 0, 0]}]})",
       "key frame 1: missing \"eye\""},
      {"string", R"({"keyframes": [{"frame": 0, "eye": [0, "a", 1], "target": [0, 0, 0]}]})",
       "key frame 0: \"eye\" must be an array of three numbers"},
      {"short", R"({"keyframes": [{"frame": 0, "eye": [0, 1], "target": [0, 0, 0]}]})",
       "key frame 0: \"eye\" must be an array of three numbers"},
      {"fraction", R"({"keyframes": [{"frame": 0.5, "eye": [0, 0, 1], "target": [0, 0, 0]}]})",
       "key frame 0: \"frame\" must be an integer"},
      {"unsorted", R"({"keyframes": [{"frame": 5, "eye": [0, 0, 1], "target": [0, 0, 0]},
                                     {"frame": 2, "eye": [0, 0, 1], "target": [0, 0, 0]}]})",
       "key frame 1: frame 2 does not come after the previous key frame's 5"},
      {"same", R"({"keyframes": [{"frame": 0, "eye": [1, 2, 3], "target": [1, 2, 3]}]})",
       "key frame 0: eye and target are the same point"},
      {"upparallel",
       R"({"keyframes": [{"frame": 0, "eye": [0, 5, 0], "target": [0, 0, 0], "up": [0, 1, 0]}]})",
       "key frame 0: up is parallel to the view direction"},
  };
  for (const auto& c : cases) {
    const std::string file = temp_file(std::string(c.name) + ".json", c.text);
    PathSpec spec;
    spec.kind = file;
    auto r = make_camera_path(spec, Aabb{}, 8, 8);
    ASSERT_FALSE(r.ok()) << c.name;
    EXPECT_EQ(r.status().message().rfind(file + ": " + c.expect, 0), 0u)
        << c.name << ": " << r.status().message();
    std::filesystem::remove(file);
  }
}

TEST(ParseCamera, ParsesAllFields) {
  auto c = parse_camera(" eye=0,0,5 ; target=0,0,0;up=0,1,0;fov=60", 100, 50);
  ASSERT_TRUE(c.ok()) << c.status().message();
  EXPECT_EQ(c->position, Vec3(0, 0, 5));
  EXPECT_EQ(c->forward, Vec3(0, 0, -1));
  EXPECT_EQ(c->up, Vec3(0, 1, 0));
  EXPECT_EQ(c->width, 100);
  EXPECT_NEAR(c->focal, 25.0 / std::tan(30 * kDeg), 1e-9);
  auto d = parse_camera("target=1,2,3;eye=1,2,13", 10, 10);
  ASSERT_TRUE(d.ok());
  EXPECT_NEAR(2 * std::atan(5 / d->focal) / kDeg, 40.0, 1e-9);
}

TEST(ParseCamera, ErrorsNameTheOptionAndTheProblem) {
  const std::pair<const char*, const char*> cases[] = {
      {"eye=nan,0,1;target=0,0,0", "camera: eye has 'nan', which is not a finite number"},
      {"eye=1e999,0,1;target=0,0,0", "camera: eye has '1e999', which is not a finite number"},
      {"eye=1,2,3;target=1,2,3", "camera: eye and target are the same point"},
      {"eye=0,0,1;target=0,0,0;fov=179", "camera: fov must be in (1, 179) degrees, got 179"},
      {"eye=0,0,1;target=0,0,0;fov=0.5", "camera: fov must be in (1, 179) degrees, got 0.5"},
      {"eye=0,0,1;target=0,0,0;fov=wide", "camera: fov 'wide' is not a finite number"},
      {"eye=0,0,1", "camera: missing target=X,Y,Z"},
      {"target=0,0,1", "camera: missing eye=X,Y,Z"},
      {"eye=0,0;target=0,0,0", "camera: eye needs three numbers X,Y,Z, got '0,0'"},
      {"eye=0,0,1;target=0,0,0;zoom=2",
       "camera: unknown key 'zoom' (expected eye, target, up, fov)"},
      {"eye=0,0,1;eye=0,0,2;target=0,0,0", "camera: eye given twice"},
      {"eye=0,3,0;target=0,0,0", "camera: up is parallel to the view direction"},
      {"eye=0,0,1;target=0,0,0;up=0,0,0", "camera: up is the zero vector"},
      {"garbage", "camera: 'garbage' is not KEY=VALUE"},
  };
  for (const auto& [text, expect] : cases) {
    auto r = parse_camera(text, 8, 8);
    ASSERT_FALSE(r.ok()) << text;
    EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
    EXPECT_EQ(r.status().message().rfind(expect, 0), 0u) << text << ": " << r.status().message();
  }
}

TEST(LoadScene, ErrorsNameTheFile) {
  const SceneOptions options;
  auto r = load_scene("/nonexistent/brain.den", options);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kNotFound);
  EXPECT_EQ(r.status().message(), "/nonexistent/brain.den: no such file");

  const std::string file = temp_file("scene.xyz", "hello");
  r = load_scene(file, options);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().message(),
            file +
                ": unknown format (expected .den .nii .nii.gz .nrrd .raw, or .obj .ply .stl "
                ".gltf .glb .off or another mesh format assimp reads, optionally .gz)");
  std::filesystem::remove(file);

  r = load_scene("builtin:teapot", options);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("builtin:teapot"), std::string::npos);
}

// The real data sets of scripts/get-data, if this checkout has them (data/, git-ignored).
std::string data_file(const std::string& name) {
  const std::string path = std::string(IBRAC_TEST_DATA_DIR) + "/" + name;
  return std::filesystem::exists(path) ? path : "";
}

// A copy of `from` under another name in a fresh temporary folder.
std::string renamed_copy(const std::string& from, const std::string& name) {
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("ibrac_sniff_" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const std::filesystem::path to = dir / name;
  std::filesystem::copy_file(from, to, std::filesystem::copy_options::overwrite_existing);
  return to.string();
}

TEST(LoadScene, RenamedFilesLoadAsTheirBytesSay) {
  const struct {
    const char* data;
    const char* renamed;
    const char* kind;  // what describe() starts with
  } cases[] = {
      {"ch2.nii.gz", "ch2.obj", "volume "},        // gzip, NIfTI-1 inside
      {"brainsmall.den", "brain.ply", "volume "},  // VolPack by its header and size
      {"head.stl", "head.nii", "mesh "},           // binary STL by its size
      {"dragon_res4.ply.gz", "dragon.den", "mesh "},
      {"2CylinderEngine.glb", "engine.stl", "mesh "},
  };
  SceneOptions options;
  options.render.volume.step_voxels = 2;
  int tried = 0;
  for (const auto& c : cases) {
    const std::string from = data_file(c.data);
    if (from.empty()) continue;
    ++tried;
    const std::string path = renamed_copy(from, c.renamed);
    auto scene = load_scene(path, options);
    ASSERT_TRUE(scene.ok()) << c.renamed << ": " << scene.status().message();
    EXPECT_EQ(scene->renderer->describe().rfind(c.kind, 0), 0u)
        << c.renamed << ": " << scene->renderer->describe();
    std::filesystem::remove(path);
  }
  if (tried == 0) GTEST_SKIP() << "no data sets in " << IBRAC_TEST_DATA_DIR << " (make get-data)";
}

TEST(LoadScene, ABrokenRenamedFileNamesWhatItIs) {
  const std::string from = data_file("ch2.nii.gz");
  if (from.empty()) GTEST_SKIP() << "no ch2.nii.gz in " << IBRAC_TEST_DATA_DIR;
  // The first 2000 bytes of ch2.nii.gz's NIfTI, gzipped again and named .obj: the header is
  // there, the voxels are not.
  auto head = read_gzip_prefix(from, 2000);
  ASSERT_TRUE(head.ok());
  head->resize(2000);
  const std::vector<uint8_t> gz = gzip_bytes(head->data(), head->size());
  const std::string path = temp_file("cut.obj", std::string(gz.begin(), gz.end()));
  auto scene = load_scene(path, SceneOptions{});
  ASSERT_FALSE(scene.ok());
  const std::string& m = scene.status().message();
  EXPECT_EQ(m.rfind(path + ": ", 0), 0u) << m;
  EXPECT_NE(m.find("(read as gzip-compressed NIfTI-1, which its bytes are)"), std::string::npos)
      << m;
  EXPECT_EQ(m.find("assimp"), std::string::npos) << m;
  std::filesystem::remove(path);
}

TEST(LoadScene, BuiltinsHaveRenderersWithBounds) {
  for (const char* spec : {"builtin:volume", "builtin:mesh"}) {
    auto r = load_scene(spec, SceneOptions{});
    ASSERT_TRUE(r.ok()) << spec << ": " << r.status().message();
    ASSERT_NE(r->renderer, nullptr);
    EXPECT_EQ(r->name, spec);
    EXPECT_FALSE(r->renderer->bounds().empty());
  }
}

// --up: each rotation turns the named axis to +y, is proper (no mirror image) and sends a Z-up
// model's front (-y) towards the default camera (+z).
TEST(UpAxisTest, RotationsStandTheNamedAxisUp) {
  const struct {
    const char* name;
    Vec3 axis;
  } cases[] = {{"x", {1, 0, 0}},   {"-x", {-1, 0, 0}}, {"y", {0, 1, 0}},
               {"-y", {0, -1, 0}}, {"z", {0, 0, 1}},   {"-z", {0, 0, -1}}};
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const std::optional<UpAxis> up = parse_up_axis(c.name);
    ASSERT_TRUE(up.has_value());
    EXPECT_STREQ(up_axis_name(*up), c.name);
    const AxisRotation r = rotation(*up);
    EXPECT_EQ(r.apply(c.axis), Vec3(0, 1, 0));
    const Vec3 ex = r.apply({1, 0, 0}), ey = r.apply({0, 1, 0}), ez = r.apply({0, 0, 1});
    EXPECT_EQ(cross(ex, ey), ez);  // right-handed: a rotation, not a reflection
  }
  EXPECT_EQ(rotation(UpAxis::kPlusZ).apply({0, -1, 0}), Vec3(0, 0, 1));
  EXPECT_TRUE(rotation(UpAxis::kPlusY).identity());
  EXPECT_EQ(parse_up_axis("+z"), UpAxis::kPlusZ);
  EXPECT_FALSE(parse_up_axis("w").has_value());
  EXPECT_FALSE(parse_up_axis("").has_value());
}

// --floor off drops the ground plane, --up z stands a Z-long file mesh up along +y.
TEST(SceneTest, MeshFileUpAndFloor) {
  const std::string path = temp_file("tall.obj",
                                     "v 0 0 0\nv 1 0 0\nv 0 0.5 0\nv 0 0 3\n"
                                     "f 1 2 3\nf 1 2 4\nf 1 3 4\nf 2 3 4\n");
  SceneOptions options;
  options.render.mesh.floor = false;
  options.render.mesh.up = UpAxis::kPlusZ;
  StatusOr<Scene> upright = load_scene(path, options);
  ASSERT_TRUE(upright.ok()) << upright.status().message();
  const Vec3 e = upright.value().renderer->bounds().extent();
  EXPECT_NEAR(e.y, 2.0, 1e-6);  // the longest side, now vertical, is scaled to 2
  EXPECT_LT(e.x, 1.0);
  options.render.mesh.floor = true;
  StatusOr<Scene> floored = load_scene(path, options);
  ASSERT_TRUE(floored.ok()) << floored.status().message();
  EXPECT_GT(floored.value().renderer->bounds().extent().x, 2.0);  // the floor is wider
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace ibrac
