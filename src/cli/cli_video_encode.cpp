// `ibrac encode --transport av1|vp9|h264`: IBRAC builds every frame as for the .ibrac stream,
// a video codec compresses it, and the file is a video stream (docs/video-stream.md).
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <system_error>

#include "base/hash.h"
#include "cli/cli_codec_options.h"
#include "cli/cli_scene_options.h"
#include "cli/cli_stats.h"
#include "cli/cli_video.h"
#include "encoder/references_ahead.h"
#include "encoder/video_stream_encoder.h"
#include "imageio/png.h"
#include "imageio/psnr.h"
#include "video/video_file_writer.h"

namespace ibrac::cli {
namespace {

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return (v.size() % 2) ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// The per-frame JSON of --stats: encode's fields of the IBRAC build, then the video ones.
std::string video_stats_json(const VideoStreamFrame& f, bool with_psnr, double psnr,
                             double full_ms) {
  StatsLine line = encode_stats_line(f.stats, f.rendered_fraction, with_psnr, psnr, full_ms);
  line.add_bool("key", f.key);
  line.add_bool("preview_depth", f.preview_depth);
  line.add_uint("preview_depth_bytes", f.preview_depth_bytes);
  line.add_bool("exact", f.exact);
  line.add_real("video_encode_ms", f.video_encode_ms, kMsDecimals);
  line.add_real("video_decode_ms", f.video_decode_ms, kMsDecimals);
  return line.json();
}

}  // namespace

void add_video_encode_options(CLI::App* app, VideoEncodeCli* cli) {
  const char* group = "Transport (issue 8: IBRAC-built frames through a video codec)";
  app->add_option(
         "--transport", cli->transport,
         wrap_help("ibrac: today's .ibrac stream. av1, vp9, h264: IBRAC builds each frame as "
                   "for ibrac, a real-time video encoder (libaom, libvpx, x264) compresses it, and "
                   "the file is a video stream (docs/video-stream.md) with the packets, cameras "
                   "and reference depth for the client's preview."))
      ->capture_default_str()
      ->check(CLI::IsMember({"ibrac", "av1", "vp9", "h264"}))
      ->group(group);
  app->add_option("--crf", cli->crf,
                  wrap_help("Constant quality on the codec's own scale (as ffmpeg names it): "
                            "AV1 and VP9 0..63, H.264 0..51; lower is better and bigger. "
                            "Default: AV1 " +
                            std::to_string(video::default_crf(video::Codec::kAv1)) + ", VP9 " +
                            std::to_string(video::default_crf(video::Codec::kVp9)) + ", H.264 " +
                            std::to_string(video::default_crf(video::Codec::kH264)) + "."))
      ->type_name("N")
      ->check(CLI::Range(0, 63))
      ->group(group);
  app->add_option("--max-bitrate", cli->max_bitrate,
                  wrap_help("Cap the stream at this many bits per second (at 30 frames/s). "
                            "Video transports: passed to the video encoder, on top of --crf. "
                            "--transport ibrac: rate control places a reference whenever a "
                            "bucket of one second's bits, filled by BITS/30 a frame, holds the "
                            "last reference's size (with --target-psnr: only when a frame "
                            "misses the target; --references 2: the shortest window it can pay "
                            "for); P-frames are always sent, so a budget below them is exceeded "
                            "and counted. 0: no cap."))
      ->type_name("BITS")
      ->check(CLI::NonNegativeNumber)
      ->group(group);
  app->add_option("--video-out", cli->video_out,
                  wrap_help("Also write the video alone in a container players open: .ivf or "
                            ".webm (AV1, VP9), .mp4 (all three)."))
      ->type_name("FILE")
      ->group(group);
  app->add_option("--preview-spacing", cli->preview_spacing,
                  wrap_help("Send a new reference's depth only when the client's preview "
                            "reference is more than this many degrees from it."))
      ->type_name("DEG")
      ->capture_default_str()
      ->check(within(0.0, 360.0))
      ->group(group);
  app->add_option("--preview-scale", cli->preview_scale,
                  wrap_help("Send the preview depth at 1/N of the width and height (N = 1, 2, "
                            "4 or 8: one depth per N x N block, its nearest surface); the page "
                            "upsamples it for its instant preview. Larger is cheaper and "
                            "coarser at silhouettes."))
      ->type_name("N")
      ->capture_default_str()
      ->check(CLI::IsMember({1, 2, 4, 8}))
      ->group(group);
  app->add_option("--preview-drop-bits", cli->preview_drop_bits,
                  wrap_help("Leave out this many low bits of each preview depth code (0 .. "
                            "--depth-bits - 8). Default: keep " +
                            std::to_string(kDefaultPreviewKeptBits) +
                            " bits, which the preview does not miss."))
      ->type_name("K")
      ->check(CLI::Range(0, 8))
      ->group(group);
  app->add_option(
         "--reference-placement", cli->reference_placement,
         wrap_help("Where IBRAC's references lie on the path: 'centered' renders each reference "
                   "for the middle of the frames it serves, before them, so that every frame "
                   "is within --max-angle of its reference on either side (about half the "
                   "references of 'behind', docs/results.md); 'behind' takes one at the frame "
                   "that needs it, as the .ibrac stream and `serve` do. Centered references "
                   "make --max-angle default to 4."))
      ->capture_default_str()
      ->check(CLI::IsMember({"centered", "behind"}))
      ->group(group);
}

Status check_video_encode_options(const CLI::App& app, const VideoEncodeCli& cli, int width,
                                  int height, int depth_bits) {
  if (cli.transport == "ibrac") {
    for (const char* name : {"--crf", "--video-out", "--preview-spacing", "--preview-scale",
                             "--preview-drop-bits", "--reference-placement"})
      if (app.count(name) > 0)
        return invalid_argument(std::string(name) +
                                " needs a video transport (--transport av1, vp9 or h264)");
    return Status::Ok();
  }
  IBRAC_ASSIGN_OR_RETURN(video::Codec codec, video::parse_codec(cli.transport));
  if (cli.crf > 51 && codec == video::Codec::kH264)
    return invalid_argument("--crf " + std::to_string(cli.crf) + " is outside 0..51 for h264");
  IBRAC_RETURN_IF_ERROR(video::check_video_size(codec, width, height));
  if (cli.preview_drop_bits > depth_bits - 8)
    return invalid_argument("--preview-drop-bits " + std::to_string(cli.preview_drop_bits) +
                            " is more than --depth-bits - 8 = " + std::to_string(depth_bits - 8));
  if (!cli.video_out.empty())
    IBRAC_RETURN_IF_ERROR(video::VideoFileWriter::check_container(cli.video_out, codec));
  return Status::Ok();
}

Status run_encode_video(const EncodeJob& job, const VideoEncodeCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(video::Codec codec, video::parse_codec(cli.transport));
  VideoStreamConfig config;
  config.ibrac = job.ibrac;
  config.video.codec = codec;
  config.video.crf = cli.crf >= 0 ? cli.crf : video::default_crf(codec);
  config.video.max_bitrate = cli.max_bitrate;
  config.preview_spacing = cli.preview_spacing;
  config.preview_depth.scale = cli.preview_scale;
  config.preview_depth.dropped_bits = cli.preview_drop_bits;
  if (config.video.crf > 51 && codec == video::Codec::kH264)
    return invalid_argument("--crf " + std::to_string(config.video.crf) +
                            " is outside 0..51 for h264");
  IBRAC_ASSIGN_OR_RETURN(auto encoder,
                         VideoStreamEncoder::create(job.renderer, job.width, job.height, config));
  std::unique_ptr<video::VideoFileWriter> video_out;
  if (!cli.video_out.empty()) {
    IBRAC_ASSIGN_OR_RETURN(video_out, video::VideoFileWriter::open(cli.video_out, codec, job.width,
                                                                   job.height, config.video.fps));
  }
  if (!job.frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(job.frames_dir, ec);
    if (ec) return io_error(job.frames_dir + ": cannot create directory: " + ec.message());
  }
  std::ofstream out(job.output, std::ios::binary);
  if (!out) return io_error(job.output + ": cannot open for writing");
  std::ofstream stats, hashes;
  if (!job.stats.empty()) {
    stats.open(job.stats);
    if (!stats) return io_error(job.stats + ": cannot open for writing");
  }
  if (!job.hashes.empty()) {
    hashes.open(job.hashes);
    if (!hashes) return io_error(job.hashes + ": cannot open for writing");
  }
  const std::vector<uint8_t> header = encoder->sequence_header();
  out.write(reinterpret_cast<const char*>(header.data()),
            static_cast<std::streamsize>(header.size()));

  std::vector<PlacedReference> placed;
  if (cli.reference_placement == "centered")
    placed = place_references_centered(job.cameras, stream_bounds(job.renderer->bounds()).center(),
                                       job.ibrac.max_angle);
  size_t next_placed = 0;

  const bool tty = isatty(fileno(stderr));
  std::vector<double> psnrs, fractions, enc_ms, dec_ms;
  size_t total_bytes = header.size(), depth_bytes = 0, keys = 0, depths = 0, i_frames = 0;
  for (size_t f = 0; f < job.cameras.size(); ++f) {
    std::optional<StatusOr<VideoStreamFrame>> encoded;
    job.arena->execute([&] {
      if (next_placed < placed.size() && placed[next_placed].first_frame == f) {
        const size_t r = placed[next_placed++].reference_frame;
        const Status s = encoder->place_reference(job.cameras[r], static_cast<uint32_t>(r));
        if (!s.ok()) {
          encoded.emplace(s);
          return;
        }
      }
      encoded.emplace(encoder->encode(job.cameras[f]));
    });
    IBRAC_ASSIGN_OR_RETURN(VideoStreamFrame frame, std::move(*encoded));
    for (const auto& r : frame.records) {
      out.write(reinterpret_cast<const char*>(r.data()), static_cast<std::streamsize>(r.size()));
      total_bytes += r.size();
    }
    depth_bytes += frame.preview_depth_bytes;
    if (video_out) {
      // The video record is the last; its payload is the packet (docs/video-stream.md 3).
      VideoRecord rec;
      IBRAC_RETURN_IF_ERROR(parse_video_record(frame.records.back(), 0, encoder->header(), &rec));
      video::Packet p;
      p.key = rec.key;
      p.data.assign(rec.payload.begin(), rec.payload.end());
      IBRAC_RETURN_IF_ERROR(video_out->write(p, static_cast<int64_t>(f)));
    }
    double psnr = 0, full_ms = 0;
    if (job.psnr) {
      const auto t0 = std::chrono::steady_clock::now();
      ColorImage full;
      job.arena->execute([&] { render_frame(*job.renderer, job.cameras[f], &full, nullptr); });
      full_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      psnr = psnr_rgb(frame.shown, full);
      psnrs.push_back(psnr);
    }
    keys += frame.key;
    depths += frame.preview_depth;
    i_frames += frame.stats.type == FrameType::kIntra;
    fractions.push_back(frame.rendered_fraction);
    enc_ms.push_back(frame.video_encode_ms);
    dec_ms.push_back(frame.video_decode_ms);
    if (stats) stats << video_stats_json(frame, job.psnr, psnr, full_ms) << "\n";
    if (hashes) hashes << frame.stats.frame << " " << hex64(frame.hash) << "\n";
    if (!job.frames_dir.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%04u.png", frame.stats.frame);
      IBRAC_RETURN_IF_ERROR(write_png(job.frames_dir + name, frame.shown));
    }
    if (tty) {
      std::fprintf(stderr, "\rframe %zu/%zu  %s%s  %.4f bpp  rendered %.4f   ", f + 1,
                   job.cameras.size(), frame_type_name(frame.stats.type), frame.key ? " key" : "",
                   frame.stats.bpp, frame.rendered_fraction);
      std::fflush(stderr);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  if (video_out) IBRAC_RETURN_IF_ERROR(video_out->finish());
  if (!out.good()) return io_error(job.output + ": write failed");
  const size_t n = job.cameras.size();
  const double pixels = static_cast<double>(job.width) * job.height;
  std::printf(
      "%s: %s video stream, %zu frame%s (%zu key, %zu IBRAC references, %zu with depth), "
      "%zu bytes (depth %zu)\n",
      job.output.c_str(), cli.transport.c_str(), n, n == 1 ? "" : "s", keys, i_frames, depths,
      total_bytes, depth_bytes);
  if (n > 0) {
    std::printf(
        "whole stream %.4f bits/pixel/frame, median rendered fraction %.4f, median video "
        "encode %.1f ms, decode %.1f ms",
        8.0 * static_cast<double>(total_bytes) / (pixels * static_cast<double>(n)),
        median(fractions), median(enc_ms), median(dec_ms));
    if (job.psnr) std::printf(", median PSNR %.2f dB", median(psnrs));
    std::printf("\n");
  }
  return Status::Ok();
}

}  // namespace ibrac::cli
