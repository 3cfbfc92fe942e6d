// The parts of the server that need no socket: client message parsing and validation
// (docs/protocol.md section 4), orbit cameras, and the mapping of request paths to the client's
// files. The network itself is tested end to end by tests/web/.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "base/version.h"
#include "decoder/little_endian.h"
#include "scene/camera_path.h"
#include "scene/scene.h"
#include "server/access.h"
#include "server/first_frame_cache.h"
#include "server/frame_header.h"
#include "server/protocol.h"
#include "server/reference_slots.h"
#include "server/render_charge.h"
#include "server/references_ahead.h"
#include "server/session_stream.h"
#include "server/slice_protocol.h"
#include "server/static_files.h"
#include "server/web_server.h"
#include "volume/volume_renderer.h"
#include "volume/volume_scene.h"

namespace ibrac::server {
namespace {

Aabb unit_box() {
  Aabb b;
  b.lo = {-1, -1, -1};
  b.hi = {1, 1, 1};
  return b;
}

TEST(ClientMessage, ParsesCamera) {
  ClientMessage m;
  ASSERT_TRUE(
      parse_client_message(R"({"type":"camera","id":7,"azimuth":30,"elevation":-10,"distance":4.5,)"
                           R"("target":[0.5,-1,2],"fov":50})",
                           &m)
          .ok());
  EXPECT_EQ(m.type, ClientMessageType::kCamera);
  ASSERT_TRUE(m.id.has_value());
  EXPECT_EQ(*m.id, 7);
  EXPECT_EQ(m.view.azimuth, 30);
  EXPECT_EQ(m.view.elevation, -10);
  EXPECT_EQ(m.view.distance, 4.5);
  EXPECT_EQ(m.view.target, (Vec3{0.5, -1, 2}));
  EXPECT_EQ(m.view.fov, 50);
}

TEST(ClientMessage, ParsesControls) {
  ClientMessage m;
  ASSERT_TRUE(parse_client_message(R"({"type":"tolerance","value":0.05})", &m).ok());
  EXPECT_EQ(m.type, ClientMessageType::kTolerance);
  EXPECT_FALSE(m.id.has_value());
  EXPECT_EQ(m.tolerance, 0.05);
  ASSERT_TRUE(parse_client_message(R"({"type":"scene","id":null,"name":"builtin:mesh"})", &m).ok());
  EXPECT_EQ(m.type, ClientMessageType::kScene);
  EXPECT_EQ(m.scene, "builtin:mesh");
  ASSERT_TRUE(parse_client_message(R"({"type":"reset","id":3})", &m).ok());
  EXPECT_EQ(m.type, ClientMessageType::kReset);
  EXPECT_EQ(*m.id, 3);
}

// Each bad message is refused with a message naming what is wrong.
TEST(ClientMessage, RejectsBadInput) {
  struct Case {
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {"{\"type\":\"camera\"", "malformed JSON"},
      {"", "malformed JSON"},
      {"[1,2]", "JSON object"},
      {R"({"id":1})", "'type'"},
      {R"({"type":"fly"})", "unknown message type"},
      {R"({"type":"camera","azimuth":"0","elevation":0,"distance":1,"target":[0,0,0]})",
       "'azimuth' must be a number"},
      {R"({"type":"camera","azimuth":0,"elevation":0,"distance":1e400,"target":[0,0,0]})",
       "malformed JSON"},
      {R"({"type":"camera","azimuth":0,"elevation":95,"distance":1,"target":[0,0,0]})",
       "'elevation'"},
      {R"({"type":"camera","azimuth":0,"elevation":0,"distance":-1,"target":[0,0,0]})",
       "'distance' must be positive"},
      {R"({"type":"camera","azimuth":0,"elevation":0,"distance":1,"target":[0,0]})", "'target'"},
      {R"({"type":"camera","azimuth":0,"elevation":0,"distance":1,"target":[0,null,0]})",
       "'target'"},
      {R"({"type":"camera","azimuth":1e300,"elevation":0,"distance":1,"target":[0,0,0]})",
       "'azimuth'"},
      {R"({"type":"camera","azimuth":0,"elevation":0,"distance":1,"target":[0,0,0],"fov":0})",
       "'fov'"},
      {R"({"type":"tolerance","value":0})", "(0, 1]"},
      {R"({"type":"tolerance","value":true})", "must be a number"},
      {R"({"type":"scene","name":5})", "'name'"},
      {R"({"type":"reset","id":-1})", "'id'"},
      {R"({"type":"reset","id":1.5})", "'id'"},
      {R"({"type":"reset","id":9007199254740992})", "'id'"},
  };
  for (const Case& c : cases) {
    ClientMessage m;
    const Status s = parse_client_message(c.text, &m);
    EXPECT_FALSE(s.ok()) << c.text;
    EXPECT_NE(s.message().find(c.expect), std::string::npos) << c.text << " -> " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << "one line: " << s.message();
  }
}

TEST(ClientMessage, KeepsIdOfRejectedMessage) {
  ClientMessage m;
  EXPECT_FALSE(parse_client_message(R"({"type":"camera","id":42})", &m).ok());
  ASSERT_TRUE(m.id.has_value());
  EXPECT_EQ(*m.id, 42);
}

TEST(ClientMessage, RejectsOversizedAndDeeplyNested) {
  ClientMessage m;
  const std::string big(kMaxClientMessageBytes + 1, ' ');
  EXPECT_NE(parse_client_message(big, &m).message().find("exceeds the limit"), std::string::npos);
  const std::string deep = std::string(20000, '[') + std::string(20000, ']');
  EXPECT_FALSE(parse_client_message(deep, &m).ok());
}

// serve --preview-spacing reaches the video stream: with 0 every new reference's frame brings
// its depth, with 360 only the first frame does, and the default sends fewer than 0.
TEST(VideoSession, PreviewSpacingDecidesWhichFramesBringDepth) {
  SceneOptions so;
  so.render = settings_for_quality(Quality::kFast);
  StatusOr<Scene> scene = load_scene("builtin:volume", so);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  PathSpec path;
  path.frames = 12;
  path.step_degrees = 4;
  StatusOr<std::vector<Camera>> cams = make_camera_path(path, scene->renderer->bounds(), 32, 32);
  ASSERT_TRUE(cams.ok());
  auto depth_frames = [&](double spacing) {
    VideoSettings v;
    v.preview_spacing = spacing;
    StatusOr<std::unique_ptr<SessionStream>> s =
        create_session_stream(Transport::kAv1, scene->renderer, 32, 32, EncoderConfig{}, v);
    EXPECT_TRUE(s.ok()) << s.status().message();
    std::vector<uint32_t> with_depth, references;
    for (const Camera& c : *cams) {
      StatusOr<SessionFrame> f = (*s)->encode(c);
      EXPECT_TRUE(f.ok());
      if (f->depth_bytes > 0) with_depth.push_back(f->stats.frame);
      if (f->stats.type == FrameType::kIntra) references.push_back(f->stats.frame);
    }
    return std::make_pair(with_depth, references);
  };
  const auto [every, refs] = depth_frames(0);
  EXPECT_EQ(every, refs);
  EXPECT_GE(refs.size(), 4u);
  EXPECT_EQ(depth_frames(360).first, std::vector<uint32_t>{0});
  const size_t by_default = depth_frames(kDefaultPreviewSpacing).first.size();
  EXPECT_GT(by_default, 1u);
  EXPECT_LT(by_default, every.size());
}

// What the server's FirstFrameCache relies on: a copy of an IBRAC stream after its first frame
// encodes the same bytes as the original from then on, and changing one does not touch the
// other; a video stream (codec state) is not copied, so it is never cached.
TEST(FirstFrameCache, CopiedStreamContinuesAsTheOriginal) {
  SceneOptions so;
  so.render = settings_for_quality(Quality::kFast);
  StatusOr<Scene> scene = load_scene("builtin:volume", so);
  ASSERT_TRUE(scene.ok()) << scene.status().message();
  PathSpec path;
  path.frames = 8;
  path.step_degrees = 3;
  StatusOr<std::vector<Camera>> cams = make_camera_path(path, scene->renderer->bounds(), 32, 32);
  ASSERT_TRUE(cams.ok());
  StatusOr<std::unique_ptr<SessionStream>> original =
      create_session_stream(Transport::kIbrac, scene->renderer, 32, 32, EncoderConfig{}, {});
  ASSERT_TRUE(original.ok());
  ASSERT_TRUE((*original)->encode((*cams)[0]).ok());
  FirstFrameCache<std::string> cache;
  ASSERT_TRUE(cache.put(**original, {"first"}));
  // The original goes on (and drifts away from the cached state) before the copy is taken.
  std::vector<std::vector<uint8_t>> expected;
  for (size_t i = 1; i < cams->size(); ++i) {
    StatusOr<SessionFrame> f = (*original)->encode((*cams)[i]);
    ASSERT_TRUE(f.ok());
    expected.push_back(f->bytes);
  }
  for (int copy = 0; copy < 2; ++copy) {
    std::unique_ptr<SessionStream> s;
    std::vector<std::string> messages;
    EXPECT_FALSE(cache.get(Transport::kAv1, &s, &messages));  // another transport's session
    ASSERT_TRUE(cache.get(Transport::kIbrac, &s, &messages));
    EXPECT_EQ(messages, std::vector<std::string>{"first"});
    EXPECT_EQ(s->sequence_header(), (*original)->sequence_header());
    for (size_t i = 1; i < cams->size(); ++i) {
      StatusOr<SessionFrame> f = s->encode((*cams)[i]);
      ASSERT_TRUE(f.ok());
      EXPECT_EQ(f->stats.frame, i);
      EXPECT_EQ(f->bytes, expected[i - 1]) << "copy " << copy << ", frame " << i;
    }
  }
  if (transport_available(Transport::kAv1)) {
    StatusOr<std::unique_ptr<SessionStream>> video =
        create_session_stream(Transport::kAv1, scene->renderer, 32, 32, EncoderConfig{}, {});
    ASSERT_TRUE(video.ok());
    FirstFrameCache<std::string> video_cache;
    EXPECT_FALSE(video_cache.put(**video, {}));
    std::unique_ptr<SessionStream> none;
    std::vector<std::string> messages;
    EXPECT_FALSE(video_cache.get(Transport::kAv1, &none, &messages));
  }
}

TEST(OrbitView, DefaultViewGivesTheDefaultCamera) {
  const Aabb b = unit_box();
  const OrbitView v = default_view(b, 320, 240);
  StatusOr<Camera> c = orbit_camera(v, 320, 240);
  ASSERT_TRUE(c.ok());
  const Camera expect = default_camera(b, 320, 240);
  EXPECT_NEAR(c->position.x, expect.position.x, 1e-12);
  EXPECT_NEAR(c->position.y, expect.position.y, 1e-12);
  EXPECT_NEAR(c->position.z, expect.position.z, 1e-12);
  EXPECT_NEAR(c->focal, expect.focal, 1e-9);
  EXPECT_TRUE(check_view(v, b).ok());
}

TEST(OrbitView, AzimuthNinetyLooksFromPlusX) {
  OrbitView v;
  v.azimuth = 90;
  v.elevation = 0;
  v.distance = 3;
  v.target = {1, 2, 3};
  StatusOr<Camera> c = orbit_camera(v, 64, 64);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->position.x, 4, 1e-12);
  EXPECT_NEAR(c->position.y, 2, 1e-12);
  EXPECT_NEAR(c->position.z, 3, 1e-12);
  EXPECT_NEAR(c->forward.x, -1, 1e-12);
  EXPECT_NEAR(c->up.y, 1, 1e-12);
  // fov 40 over 64 rows: focal = 32 / tan(20 degrees).
  EXPECT_NEAR(c->focal, 32 / std::tan(20 * std::acos(-1.0) / 180), 1e-9);
}

TEST(OrbitView, SceneRelativeLimits) {
  const Aabb b = unit_box();  // radius sqrt(3)
  OrbitView v = default_view(b, 64, 64);
  v.distance = 1e4;
  EXPECT_NE(check_view(v, b).message().find("'distance'"), std::string::npos);
  v.distance = 1e-4;
  EXPECT_FALSE(check_view(v, b).ok());
  v.distance = 5;
  v.target = {500, 0, 0};
  EXPECT_NE(check_view(v, b).message().find("'target'"), std::string::npos);
}

TEST(ServerMessages, FrameMessageIsOneJsonLineWithTheHash) {
  FrameInfo f;
  f.id = 9;
  f.stats.frame = 4;
  f.stats.type = FrameType::kPredicted;
  f.stats.bytes = 1234;
  f.stats.encode_ms = 12.3456789;
  f.hash = "0123456789abcdef";
  f.rendered_fraction = 0.25;
  const std::string s = frame_message(f);
  // Times to the microsecond, as in the --stats files (encoder/frame_stats_writer.h).
  EXPECT_NE(s.find(R"("encode_ms":12.346,)"), std::string::npos) << s;
  EXPECT_NE(s.find(R"("type":"frame")"), std::string::npos);
  EXPECT_NE(s.find(R"("id":9)"), std::string::npos);
  EXPECT_NE(s.find(R"("frame_type":"P")"), std::string::npos);
  EXPECT_NE(s.find(R"("hash":"0123456789abcdef")"), std::string::npos);
  EXPECT_NE(s.find(R"("kind":"derived")"), std::string::npos);
  EXPECT_NE(s.find(R"("rendered_fraction":0.25)"), std::string::npos);
  EXPECT_EQ(s.find(R"("key")"), std::string::npos) << "IBRAC frames carry no video fields";
  EXPECT_EQ(s.find('\n'), std::string::npos);
  f.kind = FrameKind::kVideo;
  f.key = true;
  f.depth_bytes = 321;
  f.eye = {0.1, -2.5, 1e-17};
  const std::string v = frame_message(f);
  EXPECT_NE(v.find(R"("kind":"video")"), std::string::npos) << v;
  EXPECT_NE(v.find(R"("key":true)"), std::string::npos) << v;
  EXPECT_NE(v.find(R"("depth_bytes":321)"), std::string::npos) << v;
  EXPECT_NE(v.find(R"("eye":[0.1,-2.5,1e-17])"), std::string::npos) << v;  // exact doubles
  // Invalid UTF-8 from a client never breaks the reply.
  const std::string e = error_message(std::nullopt, "bad \xff byte");
  EXPECT_NE(e.find(R"("id":null)"), std::string::npos);
}

// Section 3.5, offset by offset: what a client's DataView reads.
TEST(ServerMessages, BinaryFrameHeaderLaysOutTheFrameMessagesFields) {
  FrameInfo f;
  f.id = (int64_t{1} << 53) - 1;
  f.stats.frame = 70000;
  f.stats.type = FrameType::kPredicted;
  f.stats.residual_pixels = 8126;
  f.stats.encode_ms = 58.25;
  f.stats.ri_ms = 20.5;
  f.stats.rm_ms = 30.0;
  f.stats.entropy_ms = 4.0;
  f.hash = "9a3f0c11d2e4b567";
  f.rendered_fraction = 0.03125;
  f.view.azimuth = 12.1;
  f.view.elevation = -15;
  f.view.distance = 5.3;
  f.view.fov = 40;
  f.view.target = {0.5, -1, 2};
  const std::vector<uint8_t> records = {1, 2, 3};
  const std::vector<uint8_t> m = binary_frame_message(f, records);
  ASSERT_EQ(m.size(), 112u + 3u);
  auto u32 = [&](size_t at) { return load_u32(&m[at]); };
  auto f64 = [&](size_t at) {
    uint64_t bits = load_u32(&m[at]) | (uint64_t{load_u32(&m[at + 4])} << 32);
    double d;
    std::memcpy(&d, &bits, sizeof d);
    return d;
  };
  auto f32 = [&](size_t at) {
    const uint32_t bits = load_u32(&m[at]);
    float v;
    std::memcpy(&v, &bits, sizeof v);
    return v;
  };
  EXPECT_EQ(m[0], 112);                                     // header size
  EXPECT_EQ(m[1], 0);                                       // derived
  EXPECT_EQ(m[2], kFrameHeaderFlagP | kFrameHeaderFlagId);  // flags
  EXPECT_EQ(m[3], 0);                                       // reserved
  EXPECT_EQ(u32(4), 70000u);                                // frame number
  EXPECT_EQ(f64(8), 9007199254740991.0);                    // the id, exact
  EXPECT_EQ(u32(16), 0xd2e4b567u);                          // the hash's low half
  EXPECT_EQ(u32(20), 0x9a3f0c11u);                          // and its high half
  EXPECT_EQ(u32(24), 8126u);                                // residual pixels
  EXPECT_EQ(u32(28), 0u);                                   // depth bytes
  EXPECT_EQ(f32(32), 0.03125f);                             // rendered fraction
  EXPECT_EQ(f32(36), 58.25f);                               // encode_ms
  EXPECT_EQ(f32(40), 20.5f);
  EXPECT_EQ(f32(44), 30.0f);
  EXPECT_EQ(f32(48), 4.0f);
  EXPECT_EQ(f32(52), 0.0f);  // video_encode_ms
  EXPECT_EQ(f64(56), 12.1);
  EXPECT_EQ(f64(64), -15.0);
  EXPECT_EQ(f64(72), 5.3);
  EXPECT_EQ(f64(80), 40.0);
  EXPECT_EQ(f64(88), 0.5);
  EXPECT_EQ(f64(96), -1.0);
  EXPECT_EQ(f64(104), 2.0);
  EXPECT_EQ(m[112], 1);
  EXPECT_EQ(m[114], 3);

  // A video key frame without a request id: the eye follows, exact.
  f.id.reset();
  f.kind = FrameKind::kVideo;
  f.key = true;
  f.stats.type = FrameType::kIntra;
  f.depth_bytes = 321;
  f.eye = {0.1, -2.5, 1e-17};
  const std::vector<uint8_t> v = binary_frame_message(f, records);
  ASSERT_EQ(v.size(), 136u + 3u);
  EXPECT_EQ(v[0], 136);
  EXPECT_EQ(v[1], 2);
  EXPECT_EQ(v[2], kFrameHeaderFlagKey | kFrameHeaderFlagEye);
  EXPECT_EQ(load_u32(&v[28]), 321u);
  EXPECT_EQ(load_u32(&v[8]) | load_u32(&v[12]), 0u);  // no id: zero
  double eye[3];
  std::memcpy(eye, &v[112], sizeof eye);  // little-endian host (x86-64, WebAssembly)
  EXPECT_EQ(eye[0], 0.1);
  EXPECT_EQ(eye[1], -2.5);
  EXPECT_EQ(eye[2], 1e-17);
}

TEST(ServerMessages, BinaryFrameHeaderIsAskedForInTheQuery) {
  EXPECT_FALSE(client_wants_binary_frame_header("/ws"));
  EXPECT_FALSE(client_wants_binary_frame_header("/ws?decoders=av1"));
  EXPECT_FALSE(client_wants_binary_frame_header("/ws?frame_header=json"));
  EXPECT_FALSE(client_wants_binary_frame_header("/ws?frame_header=BINARY"));
  EXPECT_TRUE(client_wants_binary_frame_header("/ws?frame_header=binary"));
  EXPECT_TRUE(client_wants_binary_frame_header("/ws?decoders=vp9&frame_header=binary&token=ab"));
  EXPECT_NE(hello_message({}, 8, 8, true).find(R"("frame_header":"binary")"), std::string::npos);
  EXPECT_NE(hello_message({}, 8, 8).find(R"("frame_header":"json")"), std::string::npos);
}

// Section 3.7: hashes after their frames only for a client that asks, and only with binary
// frame headers (the JSON `frame` message keeps its hash).
TEST(ServerMessages, HashAfterTheFrameIsAskedForWithBinaryHeaders) {
  EXPECT_FALSE(client_wants_hash_after("/ws?frame_header=binary"));
  EXPECT_FALSE(client_wants_hash_after("/ws?frame_hash=after"));
  EXPECT_FALSE(client_wants_hash_after("/ws?frame_header=binary&frame_hash=header"));
  EXPECT_TRUE(client_wants_hash_after("/ws?decoders=av1&frame_header=binary&frame_hash=after"));
  EXPECT_NE(hello_message({}, 8, 8, true, true).find(R"("frame_hash":"after")"), std::string::npos);
  EXPECT_NE(hello_message({}, 8, 8, true).find(R"("frame_hash":"header")"), std::string::npos);
}

TEST(ServerMessages, FrameWhoseHashFollowsAndItsHashMessage) {
  FrameInfo f;
  f.stats.type = FrameType::kPredicted;
  f.stats.frame = 9;
  f.hash_follows = true;  // no hash yet: the field is 0 and the flag says why
  const std::vector<uint8_t> m = binary_frame_message(f, {1, 2, 3});
  ASSERT_EQ(m.size(), kFrameHeaderBytes + 3u);
  EXPECT_EQ(m[2], kFrameHeaderFlagP | kFrameHeaderFlagHashFollows);
  EXPECT_EQ(load_u32(&m[16]) | load_u32(&m[20]), 0u);
  const std::vector<uint8_t> h = binary_hash_message(9, "0123456789abcdef");
  ASSERT_EQ(h.size(), 16u);
  EXPECT_EQ(h[0], 16);
  EXPECT_EQ(h[1], kFrameKindHash);
  EXPECT_EQ(h[2] | h[3], 0);
  EXPECT_EQ(load_u32(&h[4]), 9u);
  EXPECT_EQ(load_u32(&h[8]), 0x89abcdefu);
  EXPECT_EQ(load_u32(&h[12]), 0x01234567u);
}

TEST(ServerMessages, HelloNamesTheProjectVersion) {
  const std::string s = hello_message({}, 64, 48);
  EXPECT_NE(s.find(std::string(R"("server":"ibrac )") + kIbracVersion + "\""), std::string::npos)
      << s;
}

TEST(ServerMessages, StreamMessageNamesTheTransport) {
  StreamInfo info;
  info.scene = "builtin:volume";
  std::string s = stream_message(info);
  EXPECT_NE(s.find(R"("transport":"ibrac")"), std::string::npos) << s;
  EXPECT_EQ(s.find(R"("codec")"), std::string::npos) << s;
  info.transport = Transport::kAv1;
  info.codec = "av01.0.04M.08";
  s = stream_message(info);
  EXPECT_NE(s.find(R"("transport":"av1")"), std::string::npos) << s;
  EXPECT_NE(s.find(R"("codec":"av01.0.04M.08")"), std::string::npos) << s;
}

TEST(ServerMessages, HelloGivesEachSceneAFileName) {
  EXPECT_EQ(scene_display_name("/srv/data/ch2.nii.gz"), "ch2.nii.gz");
  EXPECT_EQ(scene_display_name("builtin:volume"), "builtin:volume");
  const std::string s = hello_message({{"/srv/data/ch2.nii.gz", "volume"},
                                       {"builtin:mesh", "mesh"},
                                       {"/a/head.stl", "mesh"},
                                       {"/b/head.stl", "mesh"}},
                                      64, 64);
  EXPECT_NE(s.find(R"("display":"ch2.nii.gz","name":"/srv/data/ch2.nii.gz")"), std::string::npos)
      << s;
  EXPECT_NE(s.find(R"("display":"builtin:mesh")"), std::string::npos) << s;
  // One file name in two folders: the full paths tell them apart.
  EXPECT_NE(s.find(R"("display":"/a/head.stl")"), std::string::npos) << s;
  EXPECT_NE(s.find(R"("display":"/b/head.stl")"), std::string::npos) << s;
}

TEST(Transport, OptionNamesTheAllowedVideoTransports) {
  using T = Transport;
  EXPECT_EQ(*parse_transport_option("auto"), (std::vector<T>{T::kAv1, T::kVp9, T::kH264}));
  EXPECT_EQ(*parse_transport_option("vp9"), (std::vector<T>{T::kVp9}));
  EXPECT_TRUE(parse_transport_option("ibrac")->empty());
  const Status bad = parse_transport_option("hevc").status();
  EXPECT_NE(bad.message().find("--transport"), std::string::npos) << bad.message();
}

TEST(Transport, ClientDecodersComeFromTheRequestQuery) {
  using T = Transport;
  EXPECT_TRUE(client_decoders("/ws").empty());
  EXPECT_EQ(client_decoders("/ws?decoders=vp9,av1"), (std::vector<T>{T::kVp9, T::kAv1}));
  // Unknown names, repeats, "ibrac" and other keys are ignored.
  EXPECT_EQ(client_decoders("/ws?x=1&decoders=hevc,h264,h264,ibrac,&y=av1"),
            (std::vector<T>{T::kH264}));
  EXPECT_TRUE(client_decoders("/ws?decoders=").empty());
  EXPECT_TRUE(client_decoders("/ws?decoders=%61v1").empty());
}

TEST(Transport, ServerTakesTheClientsFirstAllowedCodec) {
  using T = Transport;
  const std::vector<T> all{T::kAv1, T::kVp9, T::kH264};
  EXPECT_EQ(choose_transport(all, {T::kAv1, T::kVp9, T::kH264}), T::kAv1);
  EXPECT_EQ(choose_transport(all, {T::kH264}), T::kH264);
  EXPECT_EQ(choose_transport({T::kVp9}, {T::kAv1, T::kVp9}), T::kVp9);
  EXPECT_EQ(choose_transport({T::kVp9}, {T::kAv1}), T::kIbrac);
  EXPECT_EQ(choose_transport({}, {T::kAv1}), T::kIbrac);
  EXPECT_EQ(choose_transport(all, {}), T::kIbrac) << "a version 1 client gets the IBRAC stream";
}

TEST(ClientMessage, ParsesKeyframeAndQuality) {
  ClientMessage m;
  ASSERT_TRUE(parse_client_message(R"({"type":"keyframe","id":4})", &m).ok());
  EXPECT_EQ(m.type, ClientMessageType::kKeyframe);
  EXPECT_EQ(*m.id, 4);
  ASSERT_TRUE(parse_client_message(R"({"type":"quality","crf":40})", &m).ok());
  EXPECT_EQ(m.type, ClientMessageType::kQuality);
  EXPECT_EQ(m.crf, 40);
  for (const char* bad :
       {R"({"type":"quality"})", R"({"type":"quality","crf":64})", R"({"type":"quality","crf":-1})",
        R"({"type":"quality","crf":20.5})", R"({"type":"quality","crf":"20"})"}) {
    const Status s = parse_client_message(bad, &m);
    EXPECT_NE(s.message().find("'crf' must be an integer 0..63"), std::string::npos) << bad;
  }
}

TEST(ClientMessage, ParsesTransferFunction) {
  ClientMessage m;
  ASSERT_TRUE(parse_client_message(R"({"type":"transfer_function","id":5,"name":"mine",)"
                                   R"("points":[[0,0,0,0,0],[0.5,1,0.5,0,0.2],[0.5,1,1,1,0.7]],)"
                                   R"("gradient":[0.01,0.08]})",
                                   &m)
                  .ok());
  EXPECT_EQ(m.type, ClientMessageType::kTransferFunction);
  EXPECT_EQ(*m.id, 5);
  EXPECT_EQ(m.tf.name(), "mine");
  ASSERT_EQ(m.tf.points().size(), 3u);
  EXPECT_EQ(m.tf.points()[1].g, 0.5);
  EXPECT_EQ(m.tf.points()[2].a, 0.7);
  EXPECT_EQ(m.tf.gradient_hi(), 0.08);
  // A step at 0.5: the later point holds from there on.
  EXPECT_EQ(m.tf.evaluate(0.5).a, 0.7);
  ASSERT_TRUE(parse_client_message(
                  R"({"type":"transfer_function","points":[[0.2,1,1,1,1]],"gradient":null})", &m)
                  .ok());
  EXPECT_FALSE(m.tf.has_gradient_ramp());
  EXPECT_EQ(m.tf.name(), "page");
}

// Every field of a transfer_function message is checked; the error names it.
TEST(ClientMessage, RejectsBadTransferFunctions) {
  std::string many = R"({"type":"transfer_function","points":[)";
  for (size_t i = 0; i <= kMaxTfPoints; ++i) many += std::string(i ? "," : "") + "[0,0,0,0,0]";
  many += "]}";
  const std::pair<std::string, const char*> cases[] = {
      {R"({"type":"transfer_function"})", "transfer_function: 'points' is missing"},
      {R"({"type":"transfer_function","points":[]})", "'points' must be an array of 1..64"},
      {R"({"type":"transfer_function","points":{"a":1}})", "'points' must be an array"},
      {many, "'points' must be an array of 1..64"},
      {R"({"type":"transfer_function","points":[[0,0,0,0]]})", "'points'[0] must be an array of 5"},
      {R"({"type":"transfer_function","points":[[0,0,0,0,"1"]]})", "'points'[0] must hold numbers"},
      {R"({"type":"transfer_function","points":[[0,0,0,0,0],[0.5,0,1.5,0,0]]})",
       "'points'[1][2] must be in [0, 1], got 1.5"},
      {R"({"type":"transfer_function","points":[[0,0,0,0,-0.1]]})", "'points'[0][4]"},
      {R"({"type":"transfer_function","points":[[0.6,0,0,0,0],[0.5,0,0,0,0]]})",
       "'points'[1]: value 0.5 is below the previous 0.6"},
      {R"({"type":"transfer_function","points":[[0,0,0,0,0]],"gradient":[0.1]})", "'gradient'"},
      {R"({"type":"transfer_function","points":[[0,0,0,0,0]],"gradient":[0.1,0.05]})",
       "0 <= lo < hi <= 1"},
      {R"({"type":"transfer_function","points":[[0,0,0,0,0]],"gradient":"on"})", "'gradient'"},
      {R"({"type":"transfer_function","points":[[0,0,0,0,0]],"name":7})",
       "'name' must be a string"},
  };
  for (const auto& [text, expect] : cases) {
    ClientMessage m;
    const Status s = parse_client_message(text, &m);
    EXPECT_FALSE(s.ok()) << text;
    EXPECT_NE(s.message().find(expect), std::string::npos) << text << " -> " << s.message();
    EXPECT_EQ(s.message().find('\n'), std::string::npos) << "one line: " << s.message();
  }
}

TEST(ServerMessages, StreamOfAVolumeCarriesItsTransferFunctionAndHistogram) {
  StreamInfo info;
  info.scene = "builtin:volume";
  EXPECT_EQ(stream_message(info).find("transfer_function"), std::string::npos);
  StatusOr<TransferFunction> tf = TransferFunction::parse("0 0 0 0 0\n1 1 0.5 0.25 0.75\n", "t");
  ASSERT_TRUE(tf.ok());
  const std::vector<double> histogram = {10, 0, 3};
  info.tf = &*tf;
  info.histogram = &histogram;
  const std::string s = stream_message(info);
  EXPECT_NE(s.find(R"("transfer_function":{"gradient":null,"name":"t",)"
                   R"("points":[[0.0,0.0,0.0,0.0,0.0],[1.0,1.0,0.5,0.25,0.75]]})"),
            std::string::npos)
      << s;
  EXPECT_NE(s.find(R"("histogram":[10,0,3])"), std::string::npos) << s;
}

TEST(ClientMessage, ParsesSliceRequests) {
  ClientMessage m;
  ASSERT_TRUE(
      parse_client_message(R"({"type":"slice","id":4,"orientation":"coronal","position":17})", &m)
          .ok());
  EXPECT_EQ(m.type, ClientMessageType::kSlice);
  EXPECT_EQ(m.slice, SliceOrientation::kCoronal);
  EXPECT_EQ(m.slice_position, 17);
  EXPECT_EQ(m.id, 4);
  for (const auto& [text, expect] : std::vector<std::pair<std::string, std::string>>{
           {R"({"type":"slice","position":1})", "'orientation' must be"},
           {R"({"type":"slice","orientation":"oblique","position":1})", "'orientation' must be"},
           {R"({"type":"slice","orientation":"axial"})", "'position' must be an integer"},
           {R"({"type":"slice","orientation":"axial","position":1.5})", "'position' must be"},
           {R"({"type":"slice","orientation":"axial","position":-1})", "'position' must be"},
           {R"({"type":"slice","orientation":"axial","position":1e300})", "'position' must be"},
           {R"({"type":"slice","orientation":"axial","position":"3"})", "'position' must be"}}) {
    const Status s = parse_client_message(text, &m);
    EXPECT_FALSE(s.ok()) << text;
    EXPECT_NE(s.message().find(expect), std::string::npos) << text << " -> " << s.message();
  }
}

// The built-in volume's slices: the text half says where each pixel's voxel is, the binary
// half holds the values (the built-in volume's own, as its file values are its normalized
// ones) as little-endian float32; a stream of it announces the slice counts.
TEST(ServerMessages, SliceAnswerCarriesGeometryAndValues) {
  auto data = std::make_shared<const VolumeData>(make_builtin_volume_data(12));
  StatusOr<TransferFunction> tf = TransferFunction::preset("grayscale");
  ASSERT_TRUE(tf.ok());
  StatusOr<std::shared_ptr<const VolumeRenderer>> v =
      VolumeRenderer::create(data, *tf, VolumeSettings{});
  ASSERT_TRUE(v.ok()) << v.status().message();
  EXPECT_EQ(volume_info_json(**v),
            R"({"dims":[12,12,12],"sample_type":"float32","slices":{"axial":12,"coronal":12,)"
            R"("sagittal":12},"space":"","value_range":[0.0,1.0]})");
  StatusOr<SliceReply> r = make_slice_reply(**v, 9, 0, SliceOrientation::kAxial, 5);
  ASSERT_TRUE(r.ok()) << r.status().message();
  const std::string text = slice_message(*r, **v);
  // Axial: right = +x (index i), down = -z (index k from the far end), at y index 5.
  for (const char* field :
       {R"("type":"slice")", R"("id":9,)", R"("origin":[0,5,11])", R"("right":[1,0,0])",
        R"("down":[0,0,-1])", R"("width":12)", R"("bytes":576)", R"("orientation":"axial")"})
    EXPECT_NE(text.find(field), std::string::npos) << field << " in " << text;
  const std::vector<uint8_t> payload = slice_payload(*r);
  ASSERT_EQ(payload.size(), 4u * 12 * 12);
  for (int v2 = 0; v2 < 12; ++v2) {
    for (int u = 0; u < 12; ++u) {
      const size_t at = 4 * static_cast<size_t>(v2 * 12 + u);
      const uint32_t bits = payload[at] | (payload[at + 1] << 8) | (payload[at + 2] << 16) |
                            (static_cast<uint32_t>(payload[at + 3]) << 24);
      const float want = data->grid.values[static_cast<size_t>(u + 12 * (5 + 12 * (11 - v2)))];
      EXPECT_EQ(std::bit_cast<float>(bits), want) << u << "," << v2;
    }
  }
  EXPECT_FALSE(make_slice_reply(**v, 9, 0, SliceOrientation::kAxial, 12).ok());
}

TEST(ClientMessage, ParsesClip) {
  ClientMessage m;
  ASSERT_TRUE(parse_client_message(
                  R"({"type":"clip","box":[0,0.1,0.2,1,0.9,0.5],"plane":[0,0,2,-0.25]})", &m)
                  .ok());
  EXPECT_EQ(m.type, ClientMessageType::kClip);
  EXPECT_TRUE(m.clip.box);
  EXPECT_EQ(m.clip.box_lo, (Vec3{0, 0.1, 0.2}));
  EXPECT_EQ(m.clip.box_hi, (Vec3{1, 0.9, 0.5}));
  EXPECT_TRUE(m.clip.plane);
  EXPECT_EQ(m.clip.normal, (Vec3{0, 0, 2}));
  EXPECT_EQ(m.clip.offset, -0.25);
  ASSERT_TRUE(parse_client_message(R"({"type":"clip","box":null})", &m).ok());
  EXPECT_FALSE(m.clip.any());
  const std::pair<const char*, const char*> bad[] = {
      {R"({"type":"clip","box":[0,0,0,1,1]})", "clip: 'box' must be null or an array of 6"},
      {R"({"type":"clip","box":[0,0,0,1,1,"1"]})", "'box' must be null or an array of 6"},
      {R"({"type":"clip","box":[0,0,0,1,1,1.5]})", "clip: box: z0 and z1 must be in [0, 1]"},
      {R"({"type":"clip","box":[0,0.7,0,1,0.2,1]})", "clip: box: y0 0.7 is not below y1 0.2"},
      {R"({"type":"clip","plane":[0,0,0,0]})", "clip: plane: the normal must be finite and not"},
      {R"({"type":"clip","plane":[1,0,0,2]})", "clip: plane: the offset must be in [-1, 1]"},
      {R"({"type":"clip","plane":{"n":1}})", "'plane' must be null or an array of 4"},
  };
  for (const auto& [text, expect] : bad) {
    const Status st = parse_client_message(text, &m);
    EXPECT_NE(st.message().find(expect), std::string::npos) << text << " -> " << st.message();
  }
}

TEST(ServerMessages, StreamNamesItsClip) {
  StreamInfo info;
  EXPECT_NE(stream_message(info).find(R"("clip":{"box":null,"plane":null})"), std::string::npos);
  info.clip.plane = true;
  info.clip.normal = {0, 1, 0};
  info.clip.offset = 0.5;
  EXPECT_NE(stream_message(info).find(R"("clip":{"box":null,"plane":[0.0,1.0,0.0,0.5]})"),
            std::string::npos)
      << stream_message(info);
}

TEST(ServerMessages, HelloListsTheTransferFunctionPresets) {
  const std::string s = hello_message({}, 64, 48);
  EXPECT_NE(s.find(R"("protocol":8)"), std::string::npos) << s;
  for (const std::string& name : TransferFunction::preset_names())
    EXPECT_NE(s.find("\"name\":\"" + name + "\""), std::string::npos) << name;
}

TEST(StaticFiles, MapsRequestPathsToPlainNames) {
  EXPECT_EQ(*request_path_to_name("/"), "index.html");
  EXPECT_EQ(*request_path_to_name("/app.js"), "app.js");
  EXPECT_EQ(*request_path_to_name("/app.js?v=3#x"), "app.js");
  EXPECT_EQ(*request_path_to_name("/img/logo.svg"), "img/logo.svg");
  for (const char* bad : {"", "app.js", "/../etc/passwd", "/..", "/a/../b", "/./app.js", "//etc",
                          "/a//b", "/.hidden", "/%2e%2e/x", "/a\\b", "/C:/x", "/a/"}) {
    EXPECT_FALSE(request_path_to_name(bad).ok()) << bad;
  }
  EXPECT_FALSE(request_path_to_name(std::string_view("/a\0b", 4)).ok());
}

TEST(StaticFiles, ContentTypes) {
  EXPECT_EQ(content_type_for("ibrac_decoder.wasm"), "application/wasm");
  EXPECT_EQ(content_type_for("app.js"), "text/javascript; charset=utf-8");
  EXPECT_EQ(content_type_for("index.html"), "text/html; charset=utf-8");
  EXPECT_EQ(content_type_for("x.bin"), "application/octet-stream");
}

TEST(StaticFiles, EmbeddedClientIsComplete) {
  for (const char* name :
       {"index.html", "app.js", "style.css", "decoder.js", "transport.js", "video_source.js",
        "video_worker.js", "decoder_worker.js", "worker_decoder.js", "slice_view.js"}) {
    StatusOr<std::string> f = load_client_file("", name);
    ASSERT_TRUE(f.ok()) << name;
    EXPECT_GT(f->size(), 100u) << name;
  }
  EXPECT_FALSE(load_client_file("", "nope.js").ok());
}

TEST(StaticFiles, WebRootStaysInsideItsFolder) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(testing::TempDir()) / "ibrac_web_root_test";
  fs::remove_all(dir);
  fs::create_directories(dir / "root");
  std::ofstream(dir / "root" / "page.html") << "<p>hi</p>";
  std::ofstream(dir / "secret.txt") << "secret";
  std::error_code ec;
  fs::create_symlink(dir / "secret.txt", dir / "root" / "link.txt", ec);
  const std::string root = (dir / "root").string();
  StatusOr<std::string> page = load_client_file(root, "page.html");
  ASSERT_TRUE(page.ok());
  EXPECT_EQ(*page, "<p>hi</p>");
  EXPECT_FALSE(load_client_file(root, "missing.html").ok());
  if (!ec) {
    EXPECT_FALSE(load_client_file(root, "link.txt").ok());
  }
  fs::remove_all(dir);
}

TEST(Access, LoopbackNeedsNoTokenOthersGetOne) {
  EXPECT_TRUE(is_loopback_address("127.0.0.1"));
  EXPECT_TRUE(is_loopback_address("127.3.2.1"));
  EXPECT_TRUE(is_loopback_address("::1"));
  EXPECT_TRUE(is_loopback_address("::ffff:127.0.0.1"));
  EXPECT_FALSE(is_loopback_address("0.0.0.0"));
  EXPECT_FALSE(is_loopback_address("::"));
  EXPECT_FALSE(is_loopback_address("192.168.1.10"));
  EXPECT_FALSE(is_loopback_address("128.0.0.1"));
  EXPECT_FALSE(is_loopback_address("::2"));
  EXPECT_FALSE(is_loopback_address("localhost"));

  EXPECT_EQ(required_token("127.0.0.1", "", false).value(), "");
  EXPECT_EQ(required_token("127.0.0.1", "0123456789abcdef", false).value(), "0123456789abcdef");
  EXPECT_EQ(required_token("0.0.0.0", "", true).value(), "");
  const std::string a = required_token("0.0.0.0", "", false).value();
  const std::string b = required_token("::", "", false).value();
  EXPECT_EQ(a.size(), 2 * kTokenBytes);
  EXPECT_EQ(a.find_first_not_of("0123456789abcdef"), std::string::npos);
  EXPECT_NE(a, b);
  EXPECT_FALSE(required_token("0.0.0.0", "0123456789abcdef", true).ok());
  EXPECT_FALSE(required_token("0.0.0.0", "short", false).ok());
  EXPECT_FALSE(required_token("0.0.0.0", "0123456789abcdef&x=1", false).ok());
}

TEST(Access, TokenInTheQuery) {
  EXPECT_EQ(query_value("/ws?token=ab", "token").value(), "ab");
  EXPECT_EQ(query_value("/ws?decoders=av1,vp9&token=ab&x", "token").value(), "ab");
  EXPECT_EQ(query_value("/ws?token=ab#frag", "token").value(), "ab");
  EXPECT_EQ(query_value("/ws?token=", "token").value(), "");
  EXPECT_FALSE(query_value("/ws", "token").has_value());
  EXPECT_FALSE(query_value("/ws?tokens=ab", "token").has_value());
  EXPECT_FALSE(query_value("/ws?xtoken=ab", "token").has_value());

  EXPECT_EQ(check_access("", "/ws"), Access::kAllowed);
  EXPECT_EQ(check_access("secret-token-123", "/ws?token=secret-token-123"), Access::kAllowed);
  EXPECT_EQ(check_access("secret-token-123", "/ws"), Access::kNoToken);
  EXPECT_EQ(check_access("secret-token-123", "/ws?token=secret-token-12"), Access::kWrongToken);
  EXPECT_EQ(check_access("secret-token-123", "/ws?token=secret-token-1234"), Access::kWrongToken);
  EXPECT_FALSE(token_matches("abc", ""));
  EXPECT_FALSE(token_matches("", "abc"));
  EXPECT_FALSE(token_matches("abc", "abd"));
  EXPECT_TRUE(token_matches("abc", "abc"));
}

TEST(ServeOptions, BackgroundReferencesAutoNeedsFourThreads) {
  EXPECT_TRUE(background_references_enabled("on", 1));
  EXPECT_FALSE(background_references_enabled("off", 64));
  EXPECT_FALSE(background_references_enabled("auto", 2));
  EXPECT_FALSE(background_references_enabled("auto", 3));
  EXPECT_TRUE(background_references_enabled("auto", 4));
  EXPECT_TRUE(background_references_enabled("auto", 16));
}

Camera orbit_at(double azimuth) {
  OrbitView v;
  v.azimuth = azimuth;
  v.distance = 5;
  return orbit_camera(v, 16, 16).value();
}

TEST(ReferenceSlots, NearestFirstAndASecondWithinTheAngle) {
  const Camera a = orbit_at(0), b = orbit_at(24);
  const std::vector<const Camera*> held = {&a, &b};
  const Vec3 center;
  ReferenceChoice c = choose_references(held, orbit_at(18), center, 20, 2);
  EXPECT_EQ(c.slots, (std::vector<uint8_t>{1, 0}));  // b is 6 degrees away, a 18
  EXPECT_FALSE(c.new_reference_due);
  c = choose_references(held, orbit_at(18), center, 20, 1);
  EXPECT_EQ(c.slots, (std::vector<uint8_t>{1}));
  // Beyond the angle from a: b alone; beyond it from both: due, the nearest still first.
  c = choose_references(held, orbit_at(30), center, 20, 2);
  EXPECT_EQ(c.slots, (std::vector<uint8_t>{1}));
  EXPECT_FALSE(c.new_reference_due);
  c = choose_references(held, orbit_at(50), center, 20, 2);
  EXPECT_EQ(c.slots, (std::vector<uint8_t>{1}));
  EXPECT_TRUE(c.new_reference_due);
  // (26 degrees of azimuth at elevation 15 turn the view by a little less.)
  EXPECT_GT(c.nearest_degrees, 20);
  EXPECT_LE(c.nearest_degrees, 26);
  // Reuse: back near a, a is first and no new reference is due.
  c = choose_references(held, orbit_at(2), center, 20, 2);
  EXPECT_EQ(c.slots[0], 0);
  EXPECT_FALSE(c.new_reference_due);
  // --max-angle 0: no limit by angle.
  c = choose_references(held, orbit_at(180), center, 0, 2);
  EXPECT_EQ(c.slots.size(), 2u);
  EXPECT_FALSE(c.new_reference_due);
  const std::vector<const Camera*> none = {nullptr, nullptr};
  EXPECT_TRUE(choose_references(none, a, center, 20, 2).slots.empty());
}

TEST(ReferenceSlots, NewReferenceTakesAnEmptySlotElseTheFarthest) {
  const Camera a = orbit_at(0), b = orbit_at(24);
  const Vec3 center;
  EXPECT_EQ(slot_for_new_reference(std::vector<const Camera*>{&a, nullptr}, b, center), 1);
  EXPECT_EQ(slot_for_new_reference(std::vector<const Camera*>{nullptr, &a}, b, center), 0);
  const std::vector<const Camera*> held = {&a, &b};
  EXPECT_EQ(slot_for_new_reference(held, orbit_at(30), center), 0);  // a is 30 away, b 6
  EXPECT_EQ(slot_for_new_reference(held, orbit_at(-6), center), 1);
}

OrbitView view_at(double azimuth, double elevation = 15, double distance = 5) {
  OrbitView v;
  v.azimuth = azimuth;
  v.elevation = elevation;
  v.distance = distance;
  return v;
}

TEST(ReferencesAhead, MotionGoesOnAlongTheRecentViews) {
  MotionHistory m;
  EXPECT_FALSE(m.ahead(10).has_value());  // nothing known
  m.add(view_at(0));
  EXPECT_FALSE(m.ahead(10).has_value());  // one view: no motion
  m.add(view_at(0));
  EXPECT_FALSE(m.ahead(10).has_value());  // at rest
  m.add(view_at(2));
  m.add(view_at(4));
  std::optional<OrbitView> v = m.ahead(10);
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->azimuth, 14, 1e-9);
  EXPECT_NEAR(v->elevation, 15, 1e-9);
  EXPECT_NEAR(v->distance, 5, 1e-9);
  // Only the last kMotionHistory views count: the drag turned back.
  for (double az : {2.0, 0.0, -2.0, -4.0}) m.add(view_at(az));
  v = m.ahead(10);
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->azimuth, -14, 1e-9);
  // Diagonal motion and a zoom: 10 degrees along the direction, the elevation clamped.
  m.clear();
  m.add(view_at(0, 80));
  m.add(view_at(3, 84));
  v = m.ahead(10);
  ASSERT_TRUE(v.has_value());
  EXPECT_NEAR(v->azimuth, 9, 1e-9);
  EXPECT_EQ(v->elevation, kMaxElevation);
  m.clear();
  m.add(view_at(0, 15, 5));
  m.add(view_at(0, 15, 4));
  v = m.ahead(1);
  ASSERT_TRUE(v.has_value());
  EXPECT_LT(v->distance, 4);  // zooming in goes on
  EXPECT_NEAR(std::log(4 / v->distance) * 180 / 3.14159265358979323846, 1, 1e-9);
  // Another target is a jump: no motion to follow.
  OrbitView moved = view_at(2);
  moved.target = Vec3{1, 0, 0};
  m.add(moved);
  EXPECT_FALSE(m.ahead(10).has_value());
}

TEST(ReferencesAhead, StartsWhenTheProbeLeavesTheHeldReferencesAndDropsWhenMotionTurns) {
  const Camera a = orbit_at(0), flight = orbit_at(32);
  const std::vector<const Camera*> held = {&a, nullptr};
  const Vec3 center;
  const Camera p10 = orbit_at(10), p26 = orbit_at(26), pm4 = orbit_at(-4), p60 = orbit_at(60);
  // Within --max-angle of a held reference: nothing to do.
  EXPECT_EQ(ahead_action(held, nullptr, &p10, center, 20), AheadAction::kNothing);
  // Beyond it: start; with a render in flight near the probe: keep it.
  EXPECT_EQ(ahead_action(held, nullptr, &p26, center, 20), AheadAction::kStart);
  EXPECT_EQ(ahead_action(held, &flight, &p26, center, 20), AheadAction::kNothing);
  // The drag turned back to the held one: drop the render; turned elsewhere: replace it.
  EXPECT_EQ(ahead_action(held, &flight, &pm4, center, 20), AheadAction::kDrop);
  const Camera pm30 = orbit_at(-30);
  EXPECT_EQ(ahead_action(held, &flight, &pm30, center, 20), AheadAction::kReplace);
  // Not moving (no probe), or --max-angle off: nothing, whatever is in flight.
  EXPECT_EQ(ahead_action(held, &flight, nullptr, center, 20), AheadAction::kNothing);
  EXPECT_EQ(ahead_action(held, nullptr, &p60, center, 0), AheadAction::kNothing);
}

// --background-references idle: the reference ahead goes where the foreground rule will put
// it, the first view along the motion that no held reference covers within --max-angle.
TEST(ReferencesAhead, IdleReferenceGoesWhereNoHeldReferenceCovers) {
  const Vec3 center;
  const auto camera_of = [](double azimuth) {
    return orbit_camera(view_at(azimuth), 16, 16).value();
  };
  const auto azimuth_of = [&](const std::vector<Camera>& held, MotionHistory m) {
    const std::optional<OrbitView> v = idle_reference_view(m, held, center, 20, 16, 16);
    return v ? v->azimuth : -1000.0;
  };
  MotionHistory steady;
  for (double az : {0.0, 2.0, 4.0, 6.0}) steady.add(view_at(az));
  // The held reference at 0: the view 20 degrees of turn from it (in steps of 1 degree).
  const double from_zero = azimuth_of({camera_of(0)}, steady);
  const double turn = view_change_degrees(camera_of(0), camera_of(from_zero), center);
  EXPECT_GE(turn, 20);
  EXPECT_LT(view_change_degrees(camera_of(0), camera_of(from_zero - 1), center), 20);
  EXPECT_GT(from_zero, 6);
  // Held references ahead push it on; beyond twice --max-angle ahead it is not looked for.
  EXPECT_GT(azimuth_of({camera_of(0), camera_of(from_zero)}, steady), from_zero + 6);
  EXPECT_EQ(azimuth_of({camera_of(0), camera_of(24), camera_of(44)}, steady), -1000.0);
  // Not moving, or --max-angle off: none.
  MotionHistory still;
  still.add(view_at(6));
  still.add(view_at(6));
  EXPECT_EQ(azimuth_of({camera_of(0)}, still), -1000.0);
  EXPECT_FALSE(idle_reference_view(steady, std::vector<Camera>{camera_of(0)}, center, 0, 16, 16));
  // Moving the other way: ahead on that side.
  MotionHistory back;
  for (double az : {6.0, 4.0, 2.0, 0.0}) back.add(view_at(az));
  EXPECT_LT(azimuth_of({camera_of(0)}, back), 0);
}

TEST(ServeOptions, IdleReferencesForVideoOnTwoCoresByDefault) {
  EXPECT_TRUE(idle_references_enabled("idle", 64));
  EXPECT_TRUE(idle_references_enabled("auto", 2));
  EXPECT_TRUE(idle_references_enabled("auto", 3));
  EXPECT_FALSE(idle_references_enabled("auto", 4));
  EXPECT_FALSE(idle_references_enabled("on", 2));
  EXPECT_FALSE(idle_references_enabled("off", 2));
  // The ibrac transport's only when asked for.
  EXPECT_TRUE(idle_references_enabled("idle", 2, true));
  EXPECT_FALSE(idle_references_enabled("auto", 2, true));
}

// A P-frame that came with part of a reference (the rows the idle cores left) pays for those
// rows as a render does, and for its own possible hits as any P-frame; with all of it, as the
// render alone, as before.
TEST(RenderCharge, PartOfAReferenceIsChargedAsItsRows) {
  SessionFrame p;
  p.stats.type = FrameType::kPredicted;
  p.rendered_fraction = 0.02;
  const double own = frame_charge(p, 100, 100);
  EXPECT_DOUBLE_EQ(own, kPossibleHitCharge * 200 + kRiPixelCharge * 10000);
  p.rendered_fraction = 0.52;
  p.reference_fraction = 0.5;
  EXPECT_DOUBLE_EQ(frame_charge(p, 100, 100), 5000 + own);
  p.rendered_fraction = 1;
  p.reference_fraction = 1;
  EXPECT_DOUBLE_EQ(frame_charge(p, 100, 100), 10000);
}

}  // namespace
}  // namespace ibrac::server
