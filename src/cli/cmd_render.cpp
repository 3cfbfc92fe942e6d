// `ibrac render`: renders frames of a scene with the model renderer R_M alone, as PNG files.
// The reference for every other command: what `encode` must reproduce, and what f(M), the
// cost per pixel of the paper's Table 2, is measured on.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <system_error>
#include <vector>

#include "cli/cli_scene_options.h"
#include "cli/command.h"
#include "imageio/png.h"
#include "render/model_renderer.h"
#include "video/video_encoder.h"
#include "video/video_file_writer.h"

namespace ibrac::cli {
namespace {

struct RenderCli {
  SceneCli scene;
  PathCli path;
  std::string output;  // empty: render.png for one frame, frames/ for a path
  // A video output (-o FILE.mp4|.webm|.ivf): its codec ("" = the container's), quality, rate.
  std::string codec;
  int crf = -1;  // -1: video::default_crf(codec)
  double fps = 30;
  const CLI::App* app = nullptr;  // which options were given
};

// -o names a video file: its frames go through the project's video encoder into it.
bool is_video_output(const std::string& output) {
  const std::string ext = std::filesystem::path(output).extension().string();
  return ext == ".mp4" || ext == ".webm" || ext == ".ivf";
}

// The codec of a video output: --codec, or what players open best in that container (H.264
// in .mp4, VP9 in .webm, AV1 in .ivf).
StatusOr<video::Codec> video_codec_of(const RenderCli& cli) {
  if (!cli.codec.empty()) {
    StatusOr<video::Codec> c = video::parse_codec(cli.codec);
    if (!c.ok())
      return invalid_argument("--codec: '" + cli.codec + "' (expected av1, vp9 or h264)");
    return c;
  }
  const std::string ext = std::filesystem::path(cli.output).extension().string();
  return ext == ".mp4"    ? video::Codec::kH264
         : ext == ".webm" ? video::Codec::kVp9
                          : video::Codec::kAv1;
}

// Renders into a video file, a key frame every two seconds so that players can seek.
Status write_video(const RenderCli& cli, const ModelRenderer& renderer,
                   const std::vector<Camera>& cameras, int width, int height,
                   std::vector<double>* seconds) {
  IBRAC_ASSIGN_OR_RETURN(const video::Codec codec, video_codec_of(cli));
  video::VideoEncoderConfig config;
  config.codec = codec;
  config.width = width;
  config.height = height;
  config.crf = cli.crf >= 0 ? cli.crf : video::default_crf(codec);
  config.fps = cli.fps;
  IBRAC_ASSIGN_OR_RETURN(auto encoder, video::VideoEncoder::create(config));
  IBRAC_ASSIGN_OR_RETURN(auto file,
                         video::VideoFileWriter::open(cli.output, codec, width, height, cli.fps));
  const int key_interval = std::max(1, static_cast<int>(std::lround(2 * cli.fps)));
  const bool tty = isatty(fileno(stderr));
  ColorImage image;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    render_frame(renderer, cameras[i], &image, nullptr);
    seconds->push_back(
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    IBRAC_ASSIGN_OR_RETURN(video::Packet packet, encoder->encode(image, i % key_interval == 0));
    IBRAC_RETURN_IF_ERROR(file->write(packet, static_cast<int64_t>(i)));
    if (tty) {
      std::fprintf(stderr, "\rframe %zu/%zu", i + 1, cameras.size());
      std::fflush(stderr);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  IBRAC_RETURN_IF_ERROR(file->finish());
  std::printf("wrote %s: %zu frames %dx%d, %s crf %d, %g fps\n", cli.output.c_str(), cameras.size(),
              width, height, video::codec_name(codec), config.crf, cli.fps);
  return Status::Ok();
}

std::string frame_name(size_t i) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "frame_%04zu.png", i);
  return buf;
}

// Every option, without reading a file: its errors are the command line's.
Status check_render_cli(const RenderCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(auto size, parse_size(cli.scene.size));
  IBRAC_RETURN_IF_ERROR(scene_options_from_cli(cli.scene).status());
  IBRAC_RETURN_IF_ERROR(check_path_cli(cli.path, size.first, size.second));
  if (!cli.path.path.empty() && std::filesystem::path(cli.output).extension() == ".png")
    return invalid_argument(
        "-o: a path renders several frames; give a directory or a video "
        "file (.mp4 .webm .ivf), not '" +
        cli.output + "'");
  if (!is_video_output(cli.output)) {
    for (const char* name : {"--codec", "--crf", "--fps"})
      if (cli.app->count(name) > 0)
        return invalid_argument(std::string(name) + ": applies to a video output (-o " +
                                "FILE.mp4, .webm or .ivf)");
    return Status::Ok();
  }
  IBRAC_ASSIGN_OR_RETURN(const video::Codec codec, video_codec_of(cli));
  if (!video::VideoFileWriter::check_container(cli.output, codec).ok())
    return invalid_argument("-o: " + std::string(video::codec_name(codec)) + " cannot go in '" +
                            std::filesystem::path(cli.output).extension().string() +
                            "' (.mp4 holds av1, vp9 and h264; .webm and .ivf av1 and vp9)");
  if (Status s = video::check_video_size(codec, size.first, size.second); !s.ok())
    return invalid_argument("--size: " + s.message());
  const int max_crf = codec == video::Codec::kH264 ? 51 : 63;
  if (cli.crf != -1 && (cli.crf < 0 || cli.crf > max_crf))
    return invalid_argument("--crf: " + std::string(video::codec_name(codec)) + " takes 0.." +
                            std::to_string(max_crf) + ", got " + std::to_string(cli.crf));
  if (!(cli.fps >= 1 && cli.fps <= 240))
    return invalid_argument("--fps: must be 1..240, got " + std::to_string(cli.fps));
  return Status::Ok();
}

Status run_render(const RenderCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(auto size, parse_size(cli.scene.size));
  const auto [width, height] = size;
  // A key-frame file is read before the (possibly large) data set is loaded.
  IBRAC_RETURN_IF_ERROR(validate_path_cli(cli.path, width, height));
  const bool is_path = !cli.path.path.empty();
  std::filesystem::path dir, single;
  if (is_path && !is_video_output(cli.output)) dir = cli.output.empty() ? "frames" : cli.output;
  IBRAC_ASSIGN_OR_RETURN(Scene scene, load_scene_from_cli(cli.scene));
  IBRAC_ASSIGN_OR_RETURN(std::vector<Camera> cameras,
                         cameras_from_cli(cli.path, scene.renderer->bounds(),
                                          scene.renderer->framing_bounds(), width, height));

  if (is_video_output(cli.output)) {
    std::vector<double> seconds;
    const Status written = write_video(cli, *scene.renderer, cameras, width, height, &seconds);
    if (!written.ok()) {
      std::error_code ignored;
      std::filesystem::remove(cli.output, ignored);  // no half-written video left behind
      return written;
    }
    double sum = 0;
    for (double s : seconds) sum += s;
    std::printf("time per frame: %.1f ms (mean)\n", 1e3 * sum / seconds.size());
    return Status::Ok();
  }
  std::error_code ec;
  if (is_path) {
    std::filesystem::create_directories(dir, ec);
    if (ec) return io_error(dir.string() + ": cannot create directory: " + ec.message());
  } else {
    single = cli.output.empty() ? "render.png" : cli.output;
    if (std::filesystem::is_directory(single, ec)) single /= "render.png";
  }

  const bool tty = isatty(fileno(stderr));
  std::vector<double> seconds;
  seconds.reserve(cameras.size());
  ColorImage image;
  for (size_t i = 0; i < cameras.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    render_frame(*scene.renderer, cameras[i], &image, nullptr);
    const auto t1 = std::chrono::steady_clock::now();
    seconds.push_back(std::chrono::duration<double>(t1 - t0).count());
    const std::filesystem::path file = is_path ? dir / frame_name(i) : single;
    IBRAC_RETURN_IF_ERROR(write_png(file.string(), image));
    if (is_path && tty) {
      double sum = 0;
      for (double s : seconds) sum += s;
      std::fprintf(stderr, "\rframe %zu/%zu  %.2f s/frame", i + 1, cameras.size(),
                   sum / seconds.size());
      std::fflush(stderr);
    }
  }

  double sum = 0;
  for (double s : seconds) sum += s;
  const double mean = sum / seconds.size();
  std::vector<double> sorted = seconds;
  std::sort(sorted.begin(), sorted.end());
  const size_t n = sorted.size();
  const double median = n % 2 ? sorted[n / 2] : 0.5 * (sorted[n / 2 - 1] + sorted[n / 2]);
  if (is_path) {
    if (tty)
      std::fprintf(stderr, "\n");
    else
      std::printf("rendered %zu frames  %.3g s/frame\n", n, mean);
    std::printf("wrote %zu frames %dx%d to %s/ (%s .. %s)\n", n, width, height,
                dir.string().c_str(), frame_name(0).c_str(), frame_name(n - 1).c_str());
  } else {
    std::printf("wrote %s (%dx%d)\n", single.string().c_str(), width, height);
  }
  std::printf("time per frame: %.1f ms (mean), %.1f ms (median)\n", 1e3 * mean, 1e3 * median);
  return Status::Ok();
}

const bool registered = register_command(
    {10, [](CLI::App& app) -> std::function<int()> {
       auto cli = std::make_shared<RenderCli>();
       CLI::App* sub = app.add_subcommand(
           "render", "Render frames with the model renderer alone (no IBRAC) into PNG files");
       sub->footer(
           "One frame from the default viewpoint or from --camera, or every frame of a --path.\n"
           "Prints the time per frame. Examples:\n"
           "  ibrac render --scene data/brainsmall.den -o brain.png\n"
           "  ibrac render --scene data/bunny.obj --size 512x512 --path orbit --frames 60 -o "
           "frames/\n"
           "  ibrac render --scene data/bunny.obj --path orbit --turns 1 -o fly.mp4   (a video)");
       add_scene_options(sub, &cli->scene);
       add_path_options(sub, &cli->path);
       sub->add_option("-o,--output", cli->output,
                       wrap_help("Where to write: a FILE.png for one frame (default: render.png), "
                                 "a directory for a path, which gets frame_0000.png, "
                                 "frame_0001.png, ... (default: frames/), or a video file "
                                 "FILE.mp4 (H.264), FILE.webm (VP9) or FILE.ivf (AV1) of the "
                                 "frames"))
           ->type_name("FILE|DIR");
       const char* video_group = "Video output (-o FILE.mp4|.webm|.ivf)";
       sub->add_option("--codec", cli->codec,
                       wrap_help("The video codec: av1, vp9 or h264 (.mp4 holds all three, .webm "
                                 "and .ivf av1 and vp9). Default: h264 in .mp4, vp9 in .webm, av1 "
                                 "in .ivf, which players open most widely"))
           ->type_name("av1|vp9|h264")
           ->group(video_group);
       sub->add_option("--crf", cli->crf,
                       wrap_help("Constant quality on the codec's own scale, lower is sharper: "
                                 "0..63 (av1, vp9), 0..51 (h264). Default: av1 32, vp9 32, h264 "
                                 "23"))
           ->type_name("N")
           ->group(video_group);
       sub->add_option("--fps", cli->fps,
                       wrap_help("Frames per second of the video, 1..240. Default: 30"))
           ->type_name("FPS")
           ->group(video_group);
       cli->app = sub;
       return [cli] {
         if (Status s = check_render_cli(*cli); !s.ok()) return report(s, kExitUsage);
         return report(run_render(*cli), kExitFailure);
       };
     }});

}  // namespace
}  // namespace ibrac::cli
