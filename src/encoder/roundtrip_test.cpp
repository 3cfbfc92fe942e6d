// Encoder and decoder agree bit for bit (issue 3): every derived frame the encoder reports is
// the frame the decoder makes from the stream alone, on orbit, zoom and swing paths of both
// built-in scenes, with and without derived frames as references.
#include <gtest/gtest.h>

#include <optional>
#include <thread>

#include "base/hash.h"
#include "decoder/bitstream.h"
#include "decoder/decoder.h"
#include "decoder/row_pool.h"
#include "encoder/codec_test_util.h"
#include "encoder/encoder.h"
#include "render/shared_arena.h"
#include "scene/camera_path.h"
#include "volume/volume_scene.h"

namespace ibrac {
namespace {

struct Case {
  const char* scene;
  const char* path;
  bool derived;
};

// For test names and failure messages (instead of the bytes of the struct).
void PrintTo(const Case& c, std::ostream* os) {
  *os << c.scene << " " << c.path << (c.derived ? " derived" : "");
}

class RoundTrip : public ::testing::TestWithParam<Case> {};

TEST_P(RoundTrip, DecoderReproducesEveryDerivedFrame) {
  const Case c = GetParam();
  auto renderer = testing::coarse_builtin(c.scene);
  constexpr int kW = 80, kH = 64;
  PathSpec spec;
  spec.kind = c.path;
  spec.frames = 7;
  spec.step_degrees = 3;
  auto cameras = make_camera_path(spec, renderer->bounds(), kW, kH);
  ASSERT_TRUE(cameras.ok()) << cameras.status().message();
  EncoderConfig cfg;
  cfg.derived_references = c.derived;
  cfg.max_residual = 0.5;
  cfg.max_angle = 0;
  cfg.iframe_interval = 5;
  auto enc = Encoder::create(renderer, kW, kH, cfg);
  ASSERT_TRUE(enc.ok()) << enc.status().message();
  Decoder dec(DecoderOptions{3});  // a different thread count than the encoder's
  ASSERT_TRUE(dec.set_sequence_header((*enc)->sequence_header()).ok());
  int predicted = 0;
  for (const Camera& cam : *cameras) {
    auto frame = (*enc)->encode(cam);
    ASSERT_TRUE(frame.ok()) << frame.status().message();
    DecodedFrame out;
    const Status s = dec.decode_frame(frame->record, 0, &out);
    ASSERT_TRUE(s.ok()) << s.message();
    predicted += out.type == FrameType::kPredicted;
    ASSERT_EQ(out.frame_number, frame->stats.frame);
    ASSERT_EQ(hex64(frame_hash(out.color)), hex64(frame_hash(frame->derived)))
        << c.scene << " " << c.path << " frame " << out.frame_number;
    ASSERT_TRUE(out.color.pixels == frame->derived.pixels);
    // Every possible hit is counted under exactly one reason (the stats' per-reason keys).
    const FrameStats& st = frame->stats;
    uint32_t by_reason = 0;
    for (uint32_t n : st.reasons) by_reason += n;
    if (st.type == FrameType::kPredicted) {
      EXPECT_EQ(st.reason_count(PossibleReason::kNone), 0u);
      EXPECT_EQ(by_reason, st.residual_pixels);
    } else {
      EXPECT_EQ(by_reason, 0u);
    }
  }
  EXPECT_GE(predicted, 4);
}

INSTANTIATE_TEST_SUITE_P(
    BuiltinScenes, RoundTrip,
    ::testing::Values(Case{"mesh", "orbit", false}, Case{"mesh", "zoom", false},
                      Case{"mesh", "swing", false}, Case{"mesh", "orbit", true},
                      Case{"mesh", "zoom", true}, Case{"mesh", "swing", true},
                      Case{"volume", "orbit", false}, Case{"volume", "zoom", false},
                      Case{"volume", "swing", false}, Case{"volume", "orbit", true},
                      Case{"volume", "zoom", true}, Case{"volume", "swing", true}),
    [](const ::testing::TestParamInfo<Case>& i) {
      return std::string(i.param.scene) + "_" + i.param.path + (i.param.derived ? "_derived" : "");
    });

// The server's and the CLI's threads (docs/architecture.md): R_I's rows as tasks of one shared
// TBB arena, R_M inside it, two encoders at once, give the same bytes as plain threads.
std::vector<uint8_t> encode_stream(std::shared_ptr<const ModelRenderer> renderer, EncoderConfig cfg,
                                   SharedArena* arena) {
  constexpr int kW = 80, kH = 64;
  PathSpec spec;
  spec.frames = 6;
  spec.step_degrees = 3;
  auto cameras = make_camera_path(spec, renderer->bounds(), kW, kH);
  cfg.derived_references = true;
  cfg.max_angle = 0;
  if (arena) cfg.ri_runner = arena->runner();
  auto enc = Encoder::create(renderer, kW, kH, cfg);
  std::vector<uint8_t> stream = (*enc)->sequence_header();
  for (const Camera& cam : *cameras) {
    std::optional<StatusOr<EncodedFrame>> frame;
    auto run = [&] { frame.emplace((*enc)->encode(cam)); };
    if (arena)
      arena->execute(run);
    else
      run();
    EXPECT_TRUE(frame->ok());
    if (!frame->ok()) return {};
    stream.insert(stream.end(), (*frame)->record.begin(), (*frame)->record.end());
  }
  return stream;
}

TEST(SharedArena, RowsOnTheArenaGiveTheSameStreamAsPlainThreads) {
  for (const char* scene : {"mesh", "volume"}) {
    auto renderer = testing::coarse_builtin(scene);
    EncoderConfig plain;
    plain.threads = 1;
    const std::vector<uint8_t> want = encode_stream(renderer, plain, nullptr);
    ASSERT_GT(want.size(), 80u);
    SharedArena arena(3);
    EXPECT_EQ(arena.concurrency(), 3);
    std::vector<uint8_t> a, b;
    std::thread other([&] { b = encode_stream(renderer, {}, &arena); });
    a = encode_stream(renderer, {}, &arena);
    other.join();
    EXPECT_TRUE(a == want) << scene;
    EXPECT_TRUE(b == want) << scene;
  }
}

// The decoder's own split (docs/bitstream.md section 9): one stream, with frames kept as
// references, decoded on 1, 2 and 3 plain threads and as a pool's tasks, gives the same frames.
TEST(DecoderThreads, EveryThreadCountAndAPoolDecodeTheSameFrames) {
  for (const char* scene : {"mesh", "volume"}) {
    const std::vector<uint8_t> stream =
        encode_stream(testing::coarse_builtin(scene), EncoderConfig{}, nullptr);
    StreamIndex index;
    ASSERT_TRUE(index_stream(stream, &index).ok()) << scene;
    RowPool pool(2);
    std::vector<std::vector<DecodedFrame>> decoded;
    for (const DecoderOptions& options :
         {DecoderOptions{1}, DecoderOptions{2}, DecoderOptions{3},
          DecoderOptions{0, kDefaultMaxDecodePixels, pool.runner()}}) {
      Decoder dec(options);
      ASSERT_TRUE(dec.set_sequence_header(stream).ok()) << scene;
      std::vector<DecodedFrame>& frames = decoded.emplace_back();
      for (const RecordSpan& r : index.frames) {
        ASSERT_TRUE(dec.decode_frame(r.bytes, r.offset, &frames.emplace_back()).ok()) << scene;
      }
    }
    int stored_predicted = 0;
    for (const DecodedFrame& f : decoded[0])
      stored_predicted += f.type == FrameType::kPredicted && f.stored_slot >= 0;
    EXPECT_GE(stored_predicted, 2) << scene;  // the derived references' path is covered
    for (size_t k = 1; k < decoded.size(); ++k) {
      ASSERT_EQ(decoded[k].size(), decoded[0].size());
      for (size_t i = 0; i < decoded[0].size(); ++i) {
        EXPECT_TRUE(decoded[k][i].color.pixels == decoded[0][i].color.pixels)
            << scene << ", decoder " << k << ", frame " << i;
        EXPECT_EQ(decoded[k][i].residual_pixels, decoded[0][i].residual_pixels);
      }
    }
  }
}

}  // namespace
}  // namespace ibrac
