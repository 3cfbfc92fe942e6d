// The per-frame stats writer: the exact line the CLI's --stats files hold, and the same keys
// for the same quantities in the encoder's and the decoder's lines.
#include "encoder/frame_stats_writer.h"

#include <gtest/gtest.h>

namespace ibrac {
namespace {

FrameStats predicted_stats() {
  FrameStats s;
  s.frame = 3;
  s.type = FrameType::kPredicted;
  s.bytes = 1500;
  s.bpp = 0.1171875;
  s.residual_fraction = 0.0125;
  s.residual_pixels = 1280;
  s.encode_ms = 10.5;
  s.ri_ms = 4.25;
  s.rm_ms = 5.0001;
  s.entropy_ms = 1.2;
  s.reasons[static_cast<size_t>(PossibleReason::kDepthJump)] = 1000;
  s.reasons[static_cast<size_t>(PossibleReason::kTranslucent)] = 280;
  return s;
}

TEST(FrameStatsWriter, EncodeLineHasEveryKeyInOrder) {
  const FrameStats s = predicted_stats();
  StatsLine line;
  write_frame_stats(s, s.residual_fraction, line);
  write_reason_counts(s, line);
  write_psnr(41.23456, 20.0, line);
  EXPECT_EQ(
      line.json(),
      R"({"frame":3,"type":"P","bytes":1500,"bpp":0.117188,"residual_fraction":0.012500,)"
      R"("residual_pixels":1280,"encode_ms":10.500,"ri_ms":4.250,"rm_ms":5.000,)"
      R"("entropy_ms":1.200,"rendered_fraction":0.012500,"behind_at_start":0,)"
      R"("depth_jump":1000,"left_reference":0,"unseen_start":0,"grazing_exit":0,)"
      R"("translucent":280,"references_disagree":0,"view_dependent":0,"magnified":0,"psnr_db":41.2346,)"
      R"("full_render_ms":20.000})");
}

TEST(FrameStatsWriter, ExactFrameHasNullPsnr) {
  StatsLine line;
  write_psnr(1e300, 3.5, line);
  EXPECT_EQ(line.json(), R"({"psnr_db":null,"full_render_ms":3.500})");
}

TEST(FrameStatsWriter, DecodeLineSharesTheEncodersKeys) {
  DecodedFrame f;
  f.frame_number = 3;
  f.type = FrameType::kIntra;
  f.record_bytes = 2048;
  f.residual_pixels = 4096;
  StatsLine line;
  write_decoded_frame_stats(f, 7.25, line);
  EXPECT_EQ(line.json(),
            R"({"frame":3,"type":"I","bytes":2048,"residual_pixels":4096,"decode_ms":7.250})");
}

}  // namespace
}  // namespace ibrac
