// The preview's cost and quality by preview depth scale (docs/video-stream.md 4.2; the default
// of --preview-scale, docs/results.md "Preview depth"). For each reference camera on an orbit it
// renders R_M's lossless reference, codes its depth as a `preview depth` record at every scale,
// decodes it as a client does (upsampled, nearest), pairs it with the reference's colour, warps
// it with R_I (the client's preview, Decoder::preview's fill) to cameras some degrees further on
// the orbit and compares with R_M's full render there. The colour is the lossless render, not a
// video-decoded picture, so that only the depth differs between the scales.
// It also measures the IBRAC page's quick preview (src/decoder/quick_preview.h, sample
// `quick`): the reference reduced --quick-scales times each way, R_I at the reduced size, scaled
// up bilinearly as the page's canvas does; and `stale`, the reference itself unchanged, which is
// what the page would show until the server's frame came without any preview.
//   ibrac_preview_bench --scene data/brainsmall.den --size 512x512 --png out/
// Prints one CSV line per reference, scale, sampling rule and angle.
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bench/bench_scene.h"
#include "decoder/decoder.h"
#include "decoder/intra_codec.h"
#include "decoder/quick_preview.h"
#include "decoder/video_stream.h"
#include "encoder/encoder.h"
#include "encoder/range_encoder.h"
#include "encoder/video_stream_encoder.h"
#include "imageio/png.h"
#include "imageio/psnr.h"
#include "render/model_renderer.h"

namespace ibrac {
namespace {

// The other rule one might pick: the block's top-left pixel, whatever it shows.
std::vector<uint8_t> encode_fixed_sample(const VideoSequenceHeader& seq,
                                         const PreviewDepthFormat& f,
                                         const std::vector<uint16_t>& codes) {
  const int sw = preview_depth_width(seq, f), sh = preview_depth_height(seq, f);
  std::vector<uint16_t> reduced(static_cast<size_t>(sw) * sh);
  for (int j = 0; j < sh; ++j)
    for (int i = 0; i < sw; ++i) {
      const uint16_t c = codes[static_cast<size_t>(j * f.scale) * seq.width + i * f.scale];
      reduced[static_cast<size_t>(j) * sw + i] =
          c == 0 ? 0 : static_cast<uint16_t>(((c - 1) >> f.dropped_bits) + 1);
    }
  RangeEncoder rc;
  (void)code_depth(rc, sw, sh, preview_depth_max_code(seq, f), reduced.data());
  return rc.finish();
}

// `small` scaled up to width x height by bilinear interpolation between pixel centres (edges
// clamped): what a canvas drawImage with smoothing does, near enough for a PSNR.
ColorImage scale_up_bilinear(const ColorImage& small, int width, int height) {
  ColorImage out;
  out.width = width;
  out.height = height;
  out.pixels.resize(static_cast<size_t>(width) * height);
  const double sx = static_cast<double>(small.width) / width;
  const double sy = static_cast<double>(small.height) / height;
  const auto at = [&](int x, int y) {
    x = std::clamp(x, 0, small.width - 1);
    y = std::clamp(y, 0, small.height - 1);
    return small.pixels[static_cast<size_t>(y) * small.width + x];
  };
  for (int y = 0; y < height; ++y) {
    const double fy = (y + 0.5) * sy - 0.5;
    const int y0 = static_cast<int>(std::floor(fy));
    const double wy = fy - y0;
    for (int x = 0; x < width; ++x) {
      const double fx = (x + 0.5) * sx - 0.5;
      const int x0 = static_cast<int>(std::floor(fx));
      const double wx = fx - x0;
      const Rgb8 a = at(x0, y0), b = at(x0 + 1, y0), c = at(x0, y0 + 1), d = at(x0 + 1, y0 + 1);
      const auto mix = [&](uint8_t pa, uint8_t pb, uint8_t pc, uint8_t pd) {
        const double top = pa + (pb - pa) * wx, bottom = pc + (pd - pc) * wx;
        return static_cast<uint8_t>(std::lround(top + (bottom - top) * wy));
      };
      out.pixels[static_cast<size_t>(y) * width + x] = {
          mix(a.r, b.r, c.r, d.r), mix(a.g, b.g, c.g, d.g), mix(a.b, b.b, c.b, d.b)};
    }
  }
  return out;
}

int run(int argc, char** argv) {
  CLI::App app{"Preview depth scale: bytes per record and preview PSNR (docs/video-stream.md 4.2)"};
  std::string scene = "builtin:volume", size = "512x512", quality = "high", png;
  std::vector<int> refs = {0, 60, 120}, angles = {2, 4, 6, 8, 10}, scales = {1, 2, 4, 8};
  std::vector<int> quick_scales = {4};
  int dropped = 0;
  app.add_option("--scene", scene, "Scene spec")->capture_default_str();
  app.add_option("--size", size, "WxH")->capture_default_str();
  app.add_option("--quality", quality, "fast or high")->capture_default_str();
  app.add_option("--references", refs, "Reference cameras: orbit azimuths in degrees")
      ->delimiter(',');
  app.add_option("--angles", angles, "Degrees from the reference along the orbit")->delimiter(',');
  app.add_option("--scales", scales, "Preview depth scales")->delimiter(',');
  app.add_option("--dropped-bits", dropped, "Low depth bits dropped")->capture_default_str();
  app.add_option("--quick-scales", quick_scales,
                 "Reductions of the IBRAC page's quick preview (sample 'quick'); 0: none")
      ->delimiter(',');
  app.add_option("--png", png, "Write the previews and the truth here (first reference only)");
  CLI11_PARSE(app, argc, argv);
  int width = 0, height = 0;
  if (std::sscanf(size.c_str(), "%dx%d", &width, &height) != 2) {
    std::fprintf(stderr, "ibrac_preview_bench: --size must be WxH\n");
    return 2;
  }
  int last = 0;
  for (int r : refs)
    for (int a : angles) last = std::max(last, r + a);
  PathSpec path;
  path.kind = "orbit";
  path.frames = last + 1;
  path.step_degrees = 1.0;
  auto loaded = load_bench_scene(scene, quality, path, width, height, [](RenderSettings*) {});
  if (!loaded.ok()) {
    std::fprintf(stderr, "ibrac_preview_bench: %s\n", loaded.status().message().c_str());
    return 1;
  }
  const ModelRenderer& renderer = *loaded->renderer;
  const std::vector<Camera>& cams = loaded->cameras;
  VideoSequenceHeader seq;
  seq.width = width;
  seq.height = height;
  seq.bounds = stream_bounds(renderer.bounds());
  seq.background = renderer.background();
  seq.depth_bits = kDefaultDepthBits;
  const WalkParams params{seq.bounds, kDefaultTolerance, seq.background, seq.depth_bits};
  if (!png.empty()) std::filesystem::create_directories(png);
  std::printf("reference_deg,scale,sample,angle_deg,depth_bytes,preview_psnr_db\n");
  for (int r : refs) {
    const Reference ref = render_reference(renderer, cams[static_cast<size_t>(r)], params, 0);
    std::vector<ColorImage> truth;
    for (int a : angles) {
      ColorImage full;
      render_frame(renderer, cams[static_cast<size_t>(r + a)], &full, nullptr);
      if (!png.empty() && r == refs.front())
        (void)write_png(png + "/truth_" + std::to_string(a) + ".png", full);
      truth.push_back(std::move(full));
    }
    // The page's quick preview (no depth record: the reduced reference is the client's own),
    // and the stale reference.
    for (size_t k = 0; k < angles.size(); ++k)
      std::printf("%d,1,stale,%d,0,%.3f\n", r, angles[k], psnr_rgb(ref.color, truth[k]));
    for (int q : quick_scales) {
      if (q < 1) continue;
      Reference reduced;
      reduce_reference(ref, q, params, &reduced);
      for (size_t k = 0; k < angles.size(); ++k) {
        ColorImage small;
        const Status qs =
            quick_preview(reduced, q, params, cams[static_cast<size_t>(r + angles[k])], &small);
        if (!qs.ok()) {
          std::fprintf(stderr, "ibrac_preview_bench: %s\n", qs.message().c_str());
          return 1;
        }
        const ColorImage img = scale_up_bilinear(small, width, height);
        std::printf("%d,%d,quick,%d,0,%.3f\n", r, q, angles[k], psnr_rgb(img, truth[k]));
        if (!png.empty() && r == refs.front())
          (void)write_png(
              png + "/quick_s" + std::to_string(q) + "_" + std::to_string(angles[k]) + ".png", img);
      }
    }
    for (int s : scales) {
      for (const char* sample : {"nearest", "fixed"}) {
        if (s == 1 && std::string(sample) == "fixed") continue;  // the same at scale 1
        const PreviewDepthFormat f{s, dropped};
        const std::vector<uint8_t> payload = std::string(sample) == "nearest"
                                                 ? encode_preview_depth(seq, f, ref.depth_code)
                                                 : encode_fixed_sample(seq, f, ref.depth_code);
        Reference preview;
        preview.camera = ref.camera;
        preview.color = ref.color;
        const Status st = decode_preview_depth(seq, f, payload, "bench", &preview.depth_code);
        if (!st.ok()) {
          std::fprintf(stderr, "ibrac_preview_bench: %s\n", st.message().c_str());
          return 1;
        }
        finish_reference(seq.bounds, seq.background, seq.depth_bits, &preview);
        VideoRecord rec;
        rec.type = VideoRecordType::kPreviewDepth;
        rec.camera = ref.camera;
        rec.depth_format = f;
        const size_t record_bytes = write_video_record(rec, payload).size();
        for (size_t k = 0; k < angles.size(); ++k) {
          ColorImage img;
          const Status ps = preview_from_reference(
              preview, params, cams[static_cast<size_t>(r + angles[k])], 0, &img);
          if (!ps.ok()) {
            std::fprintf(stderr, "ibrac_preview_bench: %s\n", ps.message().c_str());
            return 1;
          }
          std::printf("%d,%d,%s,%d,%zu,%.3f\n", r, s, sample, angles[k], record_bytes,
                      psnr_rgb(img, truth[k]));
          if (!png.empty() && r == refs.front())
            (void)write_png(png + "/preview_s" + std::to_string(s) + "_" + sample + "_" +
                                std::to_string(angles[k]) + ".png",
                            img);
        }
        std::fflush(stdout);
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace ibrac

int main(int argc, char** argv) {
  return ibrac::run(argc, argv);
}
