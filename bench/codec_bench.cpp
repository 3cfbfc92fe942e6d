// ibrac_codec_bench: the codec's figures on one scene and camera path (issue 3 targets; paper
// Table 1, Table 2, Fig. 5 and Fig. 6): per P-frame bits/pixel, PSNR against R_M's full render,
// residual fraction b, encode and decode time against the full render, R_I's cost per pixel,
// and the same residuals compressed by gzip -9 (the paper's coder) and zstd -19 next to ours.
//
// Prints a summary and, with --csv, one row per frame. Timings are medians of what this run
// measured on this machine; run it on an idle machine.
#include <zlib.h>
#include <zstd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "bench/bench_scene.h"
#include "decoder/decoder.h"
#include "decoder/epipolar_walk.h"
#include "encoder/encoder.h"
#include "imageio/psnr.h"
#include "scene/camera_path.h"
#include "scene/scene.h"

namespace {

using namespace ibrac;
using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return (v.size() % 2) ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

size_t gzip9_size(const std::vector<uint8_t>& in) {
  z_stream z{};
  // windowBits 31: the gzip container, as the paper's gzip wrote it.
  if (deflateInit2(&z, 9, Z_DEFLATED, 31, 9, Z_DEFAULT_STRATEGY) != Z_OK) return 0;
  std::vector<uint8_t> out(deflateBound(&z, in.size()) + 64);
  z.next_in = const_cast<Bytef*>(in.data());
  z.avail_in = static_cast<uInt>(in.size());
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out.size());
  deflate(&z, Z_FINISH);
  const size_t n = z.total_out;
  deflateEnd(&z);
  return n;
}

size_t zstd19_size(const std::vector<uint8_t>& in) {
  std::vector<uint8_t> out(ZSTD_compressBound(in.size()));
  const size_t n = ZSTD_compress(out.data(), out.size(), in.data(), in.size(), 19);
  return ZSTD_isError(n) ? 0 : n;
}

struct Row {
  uint32_t frame;
  FrameType type;
  FrameStats st;
  double psnr, full_ms, decode_ms;
  size_t raw, gzip, zstd, ours;
};

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"IBRAC codec benchmark: bits, quality and speed of a camera path",
               "ibrac_codec_bench"};
  std::string scene_spec = "builtin:volume", path = "orbit", quality = "high", csv, label;
  int width = 512, height = 512, frames = 120, ao = -1;
  double step = 2.0;
  EncoderConfig cfg;
  app.add_option("--scene", scene_spec, "Scene spec, as for ibrac")->capture_default_str();
  app.add_option("--label", label, "Name of the scene in the output (default: the spec)");
  app.add_option("--width", width)->capture_default_str();
  app.add_option("--height", height)->capture_default_str();
  app.add_option("--path", path)->capture_default_str();
  app.add_option("--frames", frames)->capture_default_str();
  app.add_option("--step", step, "Degrees per frame")->capture_default_str();
  app.add_option("--quality", quality)->capture_default_str();
  app.add_option("--ao", ao, "Ambient-occlusion rays (meshes); -1: the preset's");
  double depth_opacity = -1;
  app.add_option("--depth-opacity", depth_opacity, "Volume depth level; -1: the preset's");
  app.add_option("--tolerance", cfg.tolerance)->capture_default_str();
  app.add_option("--max-residual", cfg.max_residual)->capture_default_str();
  app.add_option("--iframe-interval", cfg.iframe_interval)->capture_default_str();
  app.add_option("--max-angle", cfg.max_angle)->capture_default_str();
  app.add_option("--depth-bits", cfg.depth_bits)->capture_default_str();
  app.add_flag("--derived-references", cfg.derived_references);
  app.add_option("--csv", csv, "Write one row per frame to this file");
  std::string summary_csv;
  app.add_option("--summary-csv", summary_csv, "Append the summary as one row to this file");
  CLI11_PARSE(app, argc, argv);
  if (label.empty()) label = scene_spec;

  PathSpec spec;
  spec.kind = path;
  spec.frames = frames;
  spec.step_degrees = step;
  auto loaded = load_bench_scene(scene_spec, quality, spec, width, height, [&](RenderSettings* r) {
    if (ao >= 0) r->mesh.ao_samples = ao;
    if (depth_opacity > 0) r->volume.depth_opacity = depth_opacity;
  });
  if (!loaded.ok()) {
    std::fprintf(stderr, "ibrac_codec_bench: %s\n", loaded.status().message().c_str());
    return 1;
  }
  const std::shared_ptr<const ModelRenderer>& renderer = loaded->renderer;
  const std::vector<Camera>& cams = loaded->cameras;
  auto enc = Encoder::create(renderer, width, height, cfg);
  if (!enc.ok()) {
    std::fprintf(stderr, "ibrac_codec_bench: %s\n", enc.status().message().c_str());
    return 1;
  }
  Decoder dec;
  if (!dec.set_sequence_header((*enc)->sequence_header()).ok()) return 1;

  std::vector<Row> rows;
  size_t total_bytes = 80;
  for (const Camera& cam : cams) {
    auto f = (*enc)->encode(cam);
    if (!f.ok()) return 1;
    Row r{};
    r.frame = f->stats.frame;
    r.type = f->stats.type;
    r.st = f->stats;
    total_bytes += f->record.size();
    const auto t0 = Clock::now();
    DecodedFrame out;
    if (!dec.decode_frame(f->record, 0, &out).ok() || out.color.pixels != f->derived.pixels) {
      std::fprintf(stderr, "ibrac_codec_bench: decoder disagrees with encoder at frame %u\n",
                   r.frame);
      return 1;
    }
    r.decode_ms = ms_since(t0);
    const auto t1 = Clock::now();
    ColorImage full;
    render_frame(*renderer, cam, &full, nullptr);
    r.full_ms = ms_since(t1);
    r.psnr = psnr_rgb(f->derived, full);
    if (r.type == FrameType::kPredicted) {
      const std::vector<uint8_t>& raw = (*enc)->last_raw_residual();
      r.raw = raw.size();
      r.gzip = gzip9_size(raw);
      r.zstd = zstd19_size(raw);
      r.ours = f->record.size() - (kFrameFixedSize + 5 + 4);  // the payload alone
    }
    rows.push_back(r);
    std::fprintf(stderr, "\r%s: frame %u/%d", label.c_str(), r.frame + 1, frames);
  }
  std::fprintf(stderr, "\n");

  std::vector<double> bpp, psnr, frac, enc_ms, dec_ms, full_ms, ri_ms, ri_us_px, speed_enc,
      speed_dec;
  size_t raw = 0, gz = 0, zs = 0, ours = 0, iframes = 0;
  const double pixels = static_cast<double>(width) * height;
  for (const Row& r : rows) {
    if (r.type != FrameType::kPredicted) {
      ++iframes;
      continue;
    }
    bpp.push_back(r.st.bpp);
    psnr.push_back(r.psnr);
    frac.push_back(r.st.residual_fraction);
    enc_ms.push_back(r.st.encode_ms);
    dec_ms.push_back(r.decode_ms);
    full_ms.push_back(r.full_ms);
    ri_ms.push_back(r.st.ri_ms);
    ri_us_px.push_back(1000.0 * r.st.ri_ms / pixels);
    speed_enc.push_back(r.full_ms / r.st.encode_ms);
    speed_dec.push_back(r.full_ms / r.decode_ms);
    raw += r.raw;
    gz += r.gzip;
    zs += r.zstd;
    ours += r.ours;
  }
  std::printf("scene %s, %dx%d, %s %d frames at %.1f deg, tolerance %g, quality %s%s\n",
              label.c_str(), width, height, path.c_str(), frames, step, cfg.tolerance,
              quality.c_str(), cfg.derived_references ? ", derived references" : "");
  std::printf("  frames: %zu I, %zu P; whole stream %zu bytes = %.4f bits/pixel/frame\n", iframes,
              bpp.size(), total_bytes, 8.0 * total_bytes / (pixels * rows.size()));
  std::printf("  P-frame medians: %.4f bits/pixel, PSNR %.2f dB, residual fraction b %.4f\n",
              median(bpp), median(psnr), median(frac));
  std::printf(
      "  P-frame medians: full render %.1f ms, encode %.1f ms (%.1fx faster), decode %.1f ms "
      "(%.1fx faster)\n",
      median(full_ms), median(enc_ms), median(speed_enc), median(dec_ms), median(speed_dec));
  std::printf("  R_I: %.1f ms per frame, %.3f us per pixel (a*sqrt(n)); f(M): %.3f us per pixel\n",
              median(ri_ms), median(ri_us_px), 1000.0 * median(full_ms) / pixels);
  std::printf(
      "  residual colors of all P-frames: raw %zu B, gzip -9 %zu B, zstd -19 %zu B, ibrac %zu B "
      "(%.2fx smaller than gzip)\n",
      raw, gz, zs, ours, ours ? static_cast<double>(gz) / ours : 0.0);
  if (!summary_csv.empty()) {
    std::ifstream probe(summary_csv);
    const bool fresh = !probe.good() || probe.peek() == std::ifstream::traits_type::eof();
    probe.close();
    std::ofstream o(summary_csv, std::ios::app);
    if (fresh)
      o << "scene,size,path,frames,step_deg,tolerance,quality,derived_refs,i_frames,p_frames,"
           "stream_bpp,"
           "p_bpp_median,p_psnr_median_db,b_median,full_render_ms,encode_ms,decode_ms,encode_"
           "speedup,"
           "decode_speedup,ri_us_per_pixel,fm_us_per_pixel,raw_residual_bytes,gzip9_bytes,zstd19_"
           "bytes,ibrac_bytes\n";
    char line[1024];
    std::snprintf(line, sizeof line,
                  "%s,%dx%d,%s,%d,%.2f,%g,%s,%d,%zu,%zu,%.5f,%.5f,%.3f,%.5f,%.2f,%.2f,%.2f,%.2f,%."
                  "2f,%.4f,%.4f,%zu,%zu,%zu,%zu\n",
                  label.c_str(), width, height, path.c_str(), frames, step, cfg.tolerance,
                  quality.c_str(), cfg.derived_references ? 1 : 0, iframes, bpp.size(),
                  8.0 * total_bytes / (pixels * rows.size()), median(bpp), median(psnr),
                  median(frac), median(full_ms), median(enc_ms), median(dec_ms), median(speed_enc),
                  median(speed_dec), median(ri_us_px), 1000.0 * median(full_ms) / pixels, raw, gz,
                  zs, ours);
    o << line;
  }
  if (!csv.empty()) {
    std::ofstream o(csv);
    o << "frame,type,bytes,bpp,psnr_db,residual_fraction,encode_ms,ri_ms,rm_ms,decode_ms,full_"
         "render_ms,raw_residual,gzip9,zstd19,ibrac_payload\n";
    for (const Row& r : rows) {
      char line[512];
      std::snprintf(line, sizeof line,
                    "%u,%s,%zu,%.5f,%.3f,%.5f,%.2f,%.2f,%.2f,%.2f,%.2f,%zu,%zu,%zu,%zu\n", r.frame,
                    frame_type_name(r.type), r.st.bytes, r.st.bpp, r.psnr > 1e9 ? 999.0 : r.psnr,
                    r.st.residual_fraction, r.st.encode_ms, r.st.ri_ms, r.st.rm_ms, r.decode_ms,
                    r.full_ms, r.raw, r.gzip, r.zstd, r.ours);
      o << line;
    }
  }
  return 0;
}
