// `ibrac render`: renders frames of a scene with the model renderer R_M alone, as PNG files.
// The reference for every other command: what `encode` must reproduce, and what f(M), the
// cost per pixel of the paper's Table 2, is measured on.
#include <unistd.h>

#include <algorithm>
#include <chrono>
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

namespace ibrac::cli {
namespace {

struct RenderCli {
  SceneCli scene;
  PathCli path;
  std::string output;  // empty: render.png for one frame, frames/ for a path
};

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
    return invalid_argument("-o: a path renders several frames; give a directory, not '" +
                            cli.output + "'");
  return Status::Ok();
}

Status run_render(const RenderCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(auto size, parse_size(cli.scene.size));
  const auto [width, height] = size;
  // A key-frame file is read before the (possibly large) data set is loaded.
  IBRAC_RETURN_IF_ERROR(validate_path_cli(cli.path, width, height));
  const bool is_path = !cli.path.path.empty();
  std::filesystem::path dir, single;
  if (is_path) dir = cli.output.empty() ? "frames" : cli.output;
  IBRAC_ASSIGN_OR_RETURN(Scene scene, load_scene_from_cli(cli.scene));
  IBRAC_ASSIGN_OR_RETURN(std::vector<Camera> cameras,
                         cameras_from_cli(cli.path, scene.renderer->bounds(), width, height));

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
           "frames/");
       add_scene_options(sub, &cli->scene);
       add_path_options(sub, &cli->path);
       sub->add_option("-o,--output", cli->output,
                       wrap_help("Where to write: a FILE.png for one frame (default: render.png), "
                                 "or a directory for a path, which gets frame_0000.png, "
                                 "frame_0001.png, ... (default: frames/)"))
           ->type_name("FILE|DIR");
       return [cli] {
         if (Status s = check_render_cli(*cli); !s.ok()) return report(s, kExitUsage);
         return report(run_render(*cli), kExitFailure);
       };
     }});

}  // namespace
}  // namespace ibrac::cli
