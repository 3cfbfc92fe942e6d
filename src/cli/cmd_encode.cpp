// `ibrac encode`: renders a camera path through the IBRAC encoder into a .ibrac stream.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

#include "base/hash.h"
#include "cli/cli_codec_options.h"
#include "cli/cli_scene_options.h"
#include "cli/cli_stats.h"
#include "cli/cli_video.h"
#include "cli/command.h"
#include "decoder/predicted_frame.h"
#include "encoder/encoder.h"
#include "encoder/rate_control.h"
#include "encoder/references_ahead.h"
#include "imageio/png.h"
#include "imageio/psnr.h"
#include "render/shared_arena.h"

namespace ibrac::cli {
namespace {

struct EncodeCli {
  SceneCli scene;
  PathCli path;
  EncoderConfig codec;
  std::string output = "seq.ibrac";
  std::string stats;
  std::string hashes;
  std::string frames_dir;
  bool psnr = false;
  int references = 1;             // 2: two references around each window (references_ahead.h)
  bool end_at_rest = false;       // a last, lossless I-frame of the last camera (a view at rest)
  double target_psnr = 0;         // rate control (encoder/rate_control.h); 0: the fixed policy
  double target_mean_psnr = 0;    // rate control on the mean PSNR; 0: none
  bool near_given = false;        // --near on the command line: rate control keeps it
  bool depth_bits_given = false;  // --depth-bits on the command line: rate control keeps it
  VideoEncodeCli video;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const size_t m = v.size() / 2;
  return (v.size() % 2) ? v[m] : 0.5 * (v[m - 1] + v[m]);
}

// The keys of the possible-hit counts in --stats, for the help.
std::string reason_keys() {
  std::string keys;
  for (int r = 1; r < kPossibleReasonCount; ++r)
    keys += (r > 1 ? ", " : "") + std::string(possible_reason_name(static_cast<PossibleReason>(r)));
  return keys;
}

// encode's default camera path.
PathCli path_or_orbit(const PathCli& p) {
  PathCli path = p;
  if (path.path.empty() && path.camera.empty()) path.path = "orbit";
  return path;
}

// The IBRAC stream under rate control: references placed by the controller, not the policy.
bool rate_controlled(const EncodeCli& cli) {
  return cli.video.transport == "ibrac" &&
         (cli.target_psnr > 0 || cli.target_mean_psnr > 0 || cli.video.max_bitrate > 0);
}

// The PSNR `near` is chosen from under rate control: the mean target if given, else the
// per-frame one; 0: none.
double near_target(const EncodeCli& cli) {
  return cli.target_mean_psnr > 0 ? cli.target_mean_psnr : cli.target_psnr;
}

// The frame rate --max-bitrate counts in, the video transports' (video_encoder.h).
constexpr double kRateControlFps = 30;

// Every option, without reading a file: its errors are the command line's.
Status check_encode_cli(const EncodeCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(auto size, parse_size(cli.scene.size));
  IBRAC_RETURN_IF_ERROR(scene_options_from_cli(cli.scene).status());
  IBRAC_RETURN_IF_ERROR(check_path_cli(path_or_orbit(cli.path), size.first, size.second));
  // A video stream's pictures are the codec's; its IBRAC references never leave the server.
  if (cli.codec.near > 0 && cli.video.transport != "ibrac")
    return invalid_argument("--near applies to --transport ibrac only, not " + cli.video.transport);
  if (cli.end_at_rest && cli.video.transport != "ibrac")
    return invalid_argument("--end-at-rest needs --transport ibrac");
  if (cli.references == 2 && cli.video.transport != "ibrac")
    return invalid_argument("--references 2 needs --transport ibrac");
  if (cli.references == 2 && cli.codec.derived_references)
    return invalid_argument("--references 2 and --derived-references exclude each other");
  if (cli.target_psnr != 0 && cli.video.transport != "ibrac")
    return invalid_argument("--target-psnr needs --transport ibrac (the video transports: --crf)");
  if (cli.target_psnr != 0 && !(cli.target_psnr >= 10 && cli.target_psnr <= 80))
    return invalid_argument("--target-psnr must be in 10..80 dB, got " +
                            std::to_string(cli.target_psnr));
  if (cli.target_mean_psnr != 0 && cli.video.transport != "ibrac")
    return invalid_argument(
        "--target-mean-psnr needs --transport ibrac (the video transports: --crf)");
  if (cli.target_mean_psnr != 0 && !(cli.target_mean_psnr >= 10 && cli.target_mean_psnr <= 80))
    return invalid_argument("--target-mean-psnr must be in 10..80 dB, got " +
                            std::to_string(cli.target_mean_psnr));
  if (rate_controlled(cli) && cli.codec.derived_references)
    return invalid_argument(
        "--target-psnr, --target-mean-psnr and --max-bitrate exclude --derived-references");
  return check_encoder_config(size.first, size.second, cli.codec);
}

Status run_encode(const EncodeCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(auto size, parse_size(cli.scene.size));
  const auto [width, height] = size;
  const PathCli path = path_or_orbit(cli.path);
  // A key-frame file is read before the (possibly large) data set is loaded.
  IBRAC_RETURN_IF_ERROR(validate_path_cli(path, width, height));
  IBRAC_ASSIGN_OR_RETURN(Scene scene, load_scene_from_cli(cli.scene));
  IBRAC_ASSIGN_OR_RETURN(std::vector<Camera> cameras,
                         cameras_from_cli(path, scene.renderer->bounds(),
                                          scene.renderer->framing_bounds(), width, height));
  // R_I and R_M share one TBB arena of --threads threads (docs/architecture.md, "Threads").
  SharedArena arena(cli.codec.threads);
  EncoderConfig codec = cli.codec;
  codec.ri_runner = arena.runner();
  if (cli.video.transport != "ibrac")
    return run_encode_video({scene.renderer, std::move(cameras), width, height, codec, cli.output,
                             cli.stats, cli.hashes, cli.frames_dir, cli.psnr, &arena},
                            cli.video);
  if (cli.references == 2) codec.max_references = 2;
  // Rate control without --depth-bits: the fewest bits whose steps R_I cannot mistake for a
  // jump on this path (depth_bits_for_path).
  if (rate_controlled(cli) && !cli.depth_bits_given)
    codec.depth_bits =
        depth_bits_for_path(cameras, stream_bounds(scene.renderer->bounds()), codec.tolerance);
  // Rate control with a target and no --near: `near` from the target and frame 0's reference,
  // rendered once here and handed to the encoder as its first I-frame.
  std::optional<Reference> first_reference;
  if (rate_controlled(cli) && near_target(cli) > 0 && !cli.near_given) {
    IBRAC_ASSIGN_OR_RETURN(auto probe, Encoder::create(scene.renderer, width, height, codec));
    arena.execute([&] {
      first_reference =
          render_reference(*scene.renderer, cameras[0], walk_params_of(probe->header()), 0);
    });
    const size_t with_depth = static_cast<size_t>(std::count_if(first_reference->depth_code.begin(),
                                                                first_reference->depth_code.end(),
                                                                [](uint16_t c) { return c != 0; }));
    codec.near = near_for_target(
        near_target(cli), static_cast<double>(with_depth) / (static_cast<double>(width) * height));
  }
  IBRAC_ASSIGN_OR_RETURN(auto encoder, Encoder::create(scene.renderer, width, height, codec));
  // --references 2: the stream order of two_reference_order; else one step per frame, each
  // through the reference policy (an empty `slots` below).
  std::vector<CodingStep> steps;
  if (rate_controlled(cli)) {
    // The controller makes the order (encode_with_rate_control below).
  } else if (cli.references == 2) {
    const Vec3 center = encoder->header().bounds.center();
    steps = two_reference_order(cameras, center,
                                place_references_around(cameras, center, codec.max_angle));
  } else {
    for (size_t f = 0; f < cameras.size(); ++f)
      steps.push_back({CodingStep::Kind::kPredicted, f, 0, {}});
  }

  if (!cli.frames_dir.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(cli.frames_dir, ec);
    if (ec) return io_error(cli.frames_dir + ": cannot create directory: " + ec.message());
  }
  std::ofstream out(cli.output, std::ios::binary);
  if (!out) return io_error(cli.output + ": cannot open for writing");
  std::ofstream stats, hashes;
  if (!cli.stats.empty()) {
    stats.open(cli.stats);
    if (!stats) return io_error(cli.stats + ": cannot open for writing");
  }
  if (!cli.hashes.empty()) {
    hashes.open(cli.hashes);
    if (!hashes) return io_error(cli.hashes + ": cannot open for writing");
  }
  const std::vector<uint8_t> header = encoder->sequence_header();
  out.write(reinterpret_cast<const char*>(header.data()),
            static_cast<std::streamsize>(header.size()));

  const bool tty = isatty(fileno(stderr));
  std::vector<double> p_bpp, p_psnr, p_fraction, p_encode_ms, full_ms;
  size_t total_bytes = header.size(), i_frames = 0, hidden_frames = 0, shown = 0, copies = 0;
  // Writes one record in stream order, with its stats, hashes, picture and PSNR. Runs in the
  // arena. `reference_copy`: a hidden reference's own frame, a P-frame from it alone.
  const auto emit = [&](EncodedFrame&& frame, size_t f, bool reference_copy) -> Status {
    out.write(reinterpret_cast<const char*>(frame.record.data()),
              static_cast<std::streamsize>(frame.record.size()));
    total_bytes += frame.record.size();
    const FrameStats& s = frame.stats;
    if (s.hidden) {
      // A reference coded ahead: in the stream and its stats, never displayed.
      ++hidden_frames;
      if (stats) stats << encode_stats_line(s, 1.0, false, 0, 0).json() << "\n";
      return Status::Ok();
    }
    ++shown;
    double psnr = 0, full_render_ms = 0;
    if (cli.psnr) {
      const auto t0 = std::chrono::steady_clock::now();
      ColorImage full;
      render_frame(*scene.renderer, cameras[f], &full, nullptr);
      full_render_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      psnr = psnr_rgb(frame.derived, full);
      full_ms.push_back(full_render_ms);
    }
    // A hidden reference's copy (an exact copy, 6.0) is counted with the references, not in
    // the P-frames' medians.
    if (reference_copy) {
      ++copies;
    } else if (s.type == FrameType::kPredicted) {
      p_bpp.push_back(s.bpp);
      p_fraction.push_back(s.residual_fraction);
      p_encode_ms.push_back(s.encode_ms);
      if (cli.psnr) p_psnr.push_back(psnr);
    } else {
      ++i_frames;
    }
    // R_M ray-cast the residual of a P-frame, all of an I-frame (residual fraction 1).
    if (stats)
      stats << encode_stats_line(s, s.residual_fraction, cli.psnr, psnr, full_render_ms).json()
            << "\n";
    if (hashes) hashes << s.frame << " " << hex64(frame_hash(frame.derived)) << "\n";
    if (!cli.frames_dir.empty()) {
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%04u.png", s.frame);
      IBRAC_RETURN_IF_ERROR(write_png(cli.frames_dir + name, frame.derived));
    }
    if (tty) {
      std::fprintf(stderr, "\rframe %zu/%zu  %s  %.4f bpp  b=%.4f  %.0f ms   ", shown,
                   cameras.size(), frame_type_name(s.type), s.bpp, s.residual_fraction,
                   s.encode_ms);
      std::fflush(stderr);
    }
    return Status::Ok();
  };

  RateControlCounts counts;
  Status status = Status::Ok();
  if (rate_controlled(cli)) {
    RateControlConfig rc;
    rc.target_psnr = cli.target_psnr;
    rc.target_mean_psnr = cli.target_mean_psnr;
    if (cli.video.max_bitrate > 0) {
      rc.bits_per_frame = static_cast<double>(cli.video.max_bitrate) / kRateControlFps;
      rc.bucket_bits = static_cast<double>(cli.video.max_bitrate);  // one second's bits
    }
    rc.references = cli.references;
    if (cli.references == 2) {
      // The first window as --max-angle places it (place_references_around).
      const auto refs =
          place_references_around(cameras, encoder->header().bounds.center(), codec.max_angle);
      rc.initial_window = refs.size() > 1 ? refs[1] : 1;
    }
    arena.execute([&] {
      status = encode_with_rate_control(*encoder, *scene.renderer, cameras, rc, emit, &counts,
                                        std::move(first_reference));
    });
    IBRAC_RETURN_IF_ERROR(status);
  }
  for (const CodingStep& step : steps) {
    const size_t f = step.frame;
    const uint32_t number = static_cast<uint32_t>(f);
    arena.execute([&] {
      StatusOr<EncodedFrame> encoded =
          cli.references != 2 ? encoder->encode(cameras[f])
          : step.kind == CodingStep::Kind::kPredicted
              ? encoder->encode_predicted_from(cameras[f], number, step.slots)
              : encoder->encode_placed_reference(cameras[f], number, step.slot,
                                                 step.kind == CodingStep::Kind::kHiddenReference);
      status = encoded.ok()
                   ? emit(std::move(*encoded), f, cli.references == 2 && step.slots.size() == 1)
                   : encoded.status();
    });
    IBRAC_RETURN_IF_ERROR(status);
  }
  // --end-at-rest: the camera stops on the last view, which follows as serve sends a view at
  // rest (Encoder::encode_rest: an I-frame with the `exact` flag, bitstream.md 5.5).
  if (cli.end_at_rest) {
    arena.execute([&] {
      StatusOr<EncodedFrame> encoded = encoder->encode_rest(cameras.back(), nullptr);
      status =
          encoded.ok() ? emit(std::move(*encoded), cameras.size() - 1, false) : encoded.status();
    });
    IBRAC_RETURN_IF_ERROR(status);
  }
  if (tty) std::fprintf(stderr, "\n");
  if (!out.good()) return io_error(cli.output + ": write failed");
  std::printf("%s: %zu frame%s (%zu I, %zu P", cli.output.c_str(), cameras.size(),
              cameras.size() == 1 ? "" : "s", i_frames, p_bpp.size());
  if (hidden_frames > 0)
    std::printf(", %zu copies of %zu hidden references", copies, hidden_frames);
  std::printf("), %zu bytes\n", total_bytes);
  if (!p_bpp.empty()) {
    std::printf(
        "P-frames: median %.4f bits/pixel, median residual fraction %.4f, median encode %.1f ms",
        median(p_bpp), median(p_fraction), median(p_encode_ms));
    if (cli.psnr)
      std::printf(", median PSNR %.2f dB, median full render %.1f ms", median(p_psnr),
                  median(full_ms));
    std::printf("\n");
  }
  if (rate_controlled(cli)) {
    const double share = counts.frame_pixels > 0
                             ? 100.0 * static_cast<double>(counts.sample_pixels) /
                                   static_cast<double>(counts.frame_pixels)
                             : 0.0;
    std::printf(
        "rate control: near %d, depth bits %d, R_M on %llu sample pixels (%.2f%% of the displayed "
        "pixels), "
        "%u trial P-frames (%llu residual pixels) and %u trial references discarded, %u frames "
        "estimated below the target, %u over the budget\n",
        encoder->header().near, encoder->header().depth_bits,
        static_cast<unsigned long long>(counts.sample_pixels), share, counts.discarded_p_frames,
        static_cast<unsigned long long>(counts.discarded_residual_pixels),
        counts.discarded_references, counts.below_target, counts.over_budget);
  }
  return Status::Ok();
}

const bool registered = register_command(
    {20, [](CLI::App& app) -> std::function<int()> {
       auto cli = std::make_shared<EncodeCli>();
       CLI::App* sub = app.add_subcommand(
           "encode",
           "Encode a camera path into a .ibrac stream: R_I predicts each frame from the reference, "
           "R_M renders only the possible hits, and the residual is entropy coded.");
       add_scene_options(sub, &cli->scene);
       add_path_options(sub, &cli->path);
       sub->get_option("--path")->description(
           wrap_help("Camera path: orbit, zoom, swing, or a key-frame .json file "
                     "(docs/camera-paths.md). Default: orbit"));
       sub->get_option("--camera")
           ->description(wrap_help(
               "Encode one frame from this camera: \"eye=X,Y,Z;target=X,Y,Z[;up=X,Y,Z][;fov=DEG]\" "
               "in world units; up defaults to 0,1,0, fov is the vertical field of view in "
               "degrees, default 40. Excludes --path"));
       add_codec_options(sub, &cli->codec, CodecUse::kRecordedPath);
       add_video_encode_options(sub, &cli->video);
       sub->add_option(
              "--references", cli->references,
              wrap_help("References per P-frame (--transport ibrac): 1, the reference policy "
                        "above; 2, a reference on either side of each window of frames, the "
                        "later coded ahead as a hidden frame and every frame between predicted "
                        "from both, the references up to 2 x --max-angle apart (bitstream "
                        "version 2, docs/bitstream.md 6.7; --max-residual and "
                        "--iframe-interval do not apply). Default: 1"))
           ->type_name("N")
           ->check(CLI::IsMember({1, 2}))
           ->group("Codec (the image-based renderer and the reference policy)");
       sub->add_option(
              "--target-psnr", cli->target_psnr,
              wrap_help(
                  "Rate control (--transport ibrac): place references so that every displayed "
                  "frame's PSNR against R_M's full render is estimated at DB or better, with as "
                  "few references as that allows; without --near, near is chosen from DB too "
                  "(at most 4), and without --depth-bits the fewest depth bits (8..12) whose code "
                  "steps stay within a 12th of --tolerance on the path. The estimate: R_M renders "
                  "one pixel of every 5x5 block (4% of "
                  "each P-frame's pixels, on top of its residual; at least 2,048 pixels, so all "
                  "of a 64x64 frame), drawn more often where the frame has contrast, and a frame "
                  "passes when its sample's MSE plus two standard errors is within DB; a frame "
                  "that fails becomes "
                  "a reference (--references 1) or shortens the window (--references 2: trial "
                  "references are rendered and thrown away). --max-angle and --max-residual "
                  "then do not apply. docs/results.md, \"Rate control\"."))
           ->type_name("DB")
           ->group("Codec (the image-based renderer and the reference policy)");
       sub->add_option(
              "--target-mean-psnr", cli->target_mean_psnr,
              wrap_help(
                  "Rate control on the mean (--transport ibrac): place references so that the "
                  "mean PSNR over the displayed frames that are not exact is estimated at DB or "
                  "better (the mean of the frames' estimates, less two of its standard errors), "
                  "with as few references as that allows: windows (--references 2) or runs of "
                  "P-frames (--references 1) grow while the running mean stays above DB, so the "
                  "error goes where R_I's frames are good. With --target-psnr too, that is every "
                  "frame's floor. Near, depth bits and the estimate as with --target-psnr. "
                  "docs/results.md, \"Whole-stream bits\"."))
           ->type_name("DB")
           ->group("Codec (the image-based renderer and the reference policy)");
       sub->add_flag("--end-at-rest", cli->end_at_rest,
                     wrap_help("After the path, the camera rests on its last view: one more "
                               "frame, that view as an I-frame sent lossless whatever --near "
                               "(the `exact` flag, docs/bitstream.md 5.5), as `ibrac serve` "
                               "sends a view at rest. --transport ibrac only"))
           ->group("Codec (the image-based renderer and the reference policy)");
       sub->add_option("-o,--output", cli->output,
                       wrap_help("The stream to write. Default: " + cli->output))
           ->type_name("FILE");
       sub->add_option(
           "--stats", cli->stats,
           wrap_help("Write one JSON object per frame: frame, type, bytes, bpp, residual_fraction, "
                     "residual_pixels, encode_ms, ri_ms, rm_ms, entropy_ms, rendered_fraction, the "
                     "possible hits by reason (" +
                     reason_keys() +
                     "), and with --psnr psnr_db (null for lossless I-frames) and full_render_ms "
                     "(docs/architecture.md, \"Per-frame stats\")."));
       sub->add_option(
           "--hashes", cli->hashes,
           wrap_help("Write '<frame> <hash>' per frame: FNV-1a 64 of the derived frame's RGB8 "
                     "pixels, the same function as 'ibrac decode --hashes'."));
       sub->add_option("--frames-dir", cli->frames_dir,
                       wrap_help("Also write each derived frame as DIR/frame_NNNN.png."));
       sub->add_flag(
           "--psnr", cli->psnr,
           wrap_help("Also render every full frame with R_M and report the derived frame's PSNR "
                     "against it (slow: this is the cost IBRAC saves)."));
       add_threads_option(sub, &cli->codec.threads, "R_I and R_M, which share them");
       for (const char* name : {"--stats", "--hashes"}) sub->get_option(name)->type_name("FILE");
       sub->get_option("--frames-dir")->type_name("DIR");
       return [cli, sub] {
         cli->near_given = sub->count("--near") > 0;
         cli->depth_bits_given = sub->count("--depth-bits") > 0;
         Status usage = check_encode_cli(*cli);
         if (usage.ok()) {
           const auto size = parse_size(cli->scene.size);  // checked by check_encode_cli
           usage = check_video_encode_options(*sub, cli->video, size->first, size->second,
                                              cli->codec.depth_bits);
         }
         if (!usage.ok()) return report(usage, kExitUsage);
         if (cli->video.transport != "ibrac" && cli->video.reference_placement == "centered" &&
             sub->count("--max-angle") == 0)
           cli->codec.max_angle = kCenteredMaxAngle;
         return report(run_encode(*cli), kExitFailure);
       };
     }});

}  // namespace
}  // namespace ibrac::cli
