// `ibrac serve`: the web remote-rendering server. Loads one or more scenes, then serves the
// browser client and streams IBRAC frames over a WebSocket (docs/protocol.md) until Ctrl-C.
#include <cstdio>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "cli/cli_codec_options.h"
#include "cli/cli_scene_options.h"
#include "cli/cli_serve_urls.h"
#include "cli/command.h"
#include "encoder/encoder.h"
#include "server/access.h"
#include "server/session_memory.h"
#include "server/web_server.h"

namespace ibrac::cli {
namespace {

// `serve --references`: the reference slots each client holds (docs/results.md, session 7).
// On a drag 60 degrees forth and back, 4 slots let the way back reuse every reference (2 of 60
// steps waited for a full render against 4 with one slot, 8.6 kB a step against 14.1).
constexpr int kDefaultServeReferences = 4;

struct ServeCli {
  SceneCli scene;
  std::vector<std::string> scenes;  // --scene, repeatable
  std::string bind = "127.0.0.1";
  int port = 8080;
  EncoderConfig codec;
  std::string web_root;
  int max_sessions = 16;
  int max_message_rate = 500;
  int idle_timeout = 600;
  int64_t max_session_memory = server::kDefaultMaxSessionMemoryMiB;
  std::string token;      // --token
  bool no_token = false;  // --no-token
  bool verbose = false;
  std::string transport = "auto";
  int crf = -1;
  int64_t max_bitrate = 0;
  int rest_ms = 300;
  std::string background_references = "auto";
  std::string references_ahead = "on";
  int references = kDefaultServeReferences;
  int preview_scale = kDefaultPreviewScale;
  double preview_spacing = kDefaultPreviewSpacing;
};

std::string join(const std::vector<std::string>& v) {
  std::string s;
  for (const std::string& e : v) s += (s.empty() ? "" : ", ") + e;
  return s;
}

// The scenes to serve: --scene, repeatable; builtin:volume when none is given.
std::vector<std::string> scene_names(const ServeCli& cli) {
  std::vector<std::string> names = cli.scenes;
  if (names.empty()) names.push_back(SceneCli{}.scene);
  return names;
}

// What follows each address to open: the access token's query, if one is required
// (docs/security.md). Without one on a non-loopback address, a warning goes first.
std::string token_suffix(const std::string& url, const std::string& token,
                         const std::string& bind) {
  if (!token.empty()) return "?token=" + token;
  if (!server::is_loopback_address(bind))
    std::fprintf(stderr,
                 "ibrac: warning: --no-token: anyone who can reach %s can watch the scenes\n",
                 url.c_str());
  return "";
}

// The server's options without its scenes.
StatusOr<server::ServeOptions> serve_options(const ServeCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(auto size, parse_size(cli.scene.size));
  server::ServeOptions options;
  options.bind = cli.bind;
  options.port = cli.port;
  options.width = size.first;
  options.height = size.second;
  options.codec = cli.codec;
  options.web_root = cli.web_root;
  options.max_sessions = cli.max_sessions;
  options.max_message_rate = cli.max_message_rate;
  options.idle_timeout_s = cli.idle_timeout;
  options.max_session_memory_mib = cli.max_session_memory;
  IBRAC_RETURN_IF_ERROR(server::check_serve_options(options));  // --bind first: a valid address
  IBRAC_ASSIGN_OR_RETURN(options.token, server::required_token(cli.bind, cli.token, cli.no_token));
  IBRAC_ASSIGN_OR_RETURN(options.transports, server::parse_transport_option(cli.transport));
  for (server::Transport t : options.transports) {
    // Asked for by name (not by auto), a transport this build cannot stream is an error.
    if (cli.transport != "auto" && !server::transport_available(t))
      return invalid_argument(std::string("--transport: ") + server::transport_name(t) +
                              " is not available in this build");
  }
  if (cli.crf > 51) {
    // H.264's scale ends at 51: asked for by name that is an error; auto leaves h264 out.
    if (cli.transport == "h264")
      return invalid_argument("--crf: h264 takes 0..51, got " + std::to_string(cli.crf));
    std::erase(options.transports, server::Transport::kH264);
  }
  options.video.crf = cli.crf;
  options.video.max_bitrate = cli.max_bitrate;
  options.video.preview_scale = cli.preview_scale;
  options.video.preview_spacing = cli.preview_spacing;
  options.rest_ms = cli.rest_ms;
  // The slots each client holds (reference_slots.h); several need references that are
  // rendered, not derived, and the slots' own policy instead of a count.
  if (cli.references > 1 && cli.codec.derived_references)
    return invalid_argument("--references " + std::to_string(cli.references) +
                            " and --derived-references exclude each other");
  if (cli.references > 1 && cli.codec.iframe_interval > 0)
    return invalid_argument("--iframe-interval needs --references 1");
  options.codec.max_references = cli.references;
  options.background_references = server::background_references_enabled(
      cli.background_references, std::thread::hardware_concurrency());
  options.idle_references = server::idle_references_enabled(cli.background_references,
                                                            std::thread::hardware_concurrency());
  options.idle_references_ibrac = server::idle_references_enabled(
      cli.background_references, std::thread::hardware_concurrency(), true);
  options.references_ahead = cli.references_ahead == "on";
  return options;
}

// Every option, without loading a scene: its errors are the command line's.
Status check_serve_cli(const ServeCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(server::ServeOptions options, serve_options(cli));
  IBRAC_RETURN_IF_ERROR(scene_options_from_cli(cli.scene).status());
  const std::vector<std::string> names = scene_names(cli);
  for (size_t i = 0; i < names.size(); ++i) {
    for (size_t j = 0; j < i; ++j)
      if (names[i] == names[j])
        return invalid_argument("--scene: '" + names[i] + "' is given twice");
  }
  IBRAC_RETURN_IF_ERROR(check_encoder_config(options.width, options.height, options.codec));
  IBRAC_RETURN_IF_ERROR(server::check_session_memory(options.transports, options.width,
                                                     options.height, options.max_session_memory_mib,
                                                     options.codec.max_references));
  return server::check_serve_options(options);
}

Status run_serve(const ServeCli& cli) {
  IBRAC_ASSIGN_OR_RETURN(server::ServeOptions options, serve_options(cli));
  const std::vector<std::string> names = scene_names(cli);
  const std::pair<int, int> size{options.width, options.height};
  for (const std::string& name : names) {
    SceneCli one = cli.scene;
    one.scene = name;
    IBRAC_ASSIGN_OR_RETURN(Scene scene, load_scene_from_cli(one));
    options.scenes.push_back({name, scene.renderer});
  }
  const std::string what = (names.size() == 1 ? "scene " : "scenes ") + join(names) + ", " +
                           std::to_string(size.first) + "x" + std::to_string(size.second);
  options.on_listening = [what, token = options.token,
                          bind = options.bind](const std::string& url) {
    const std::vector<std::string> urls = urls_to_open(url, token_suffix(url, token, bind));
    std::printf("ibrac: serving %s (%s); Ctrl-C to stop\n", urls[0].c_str(), what.c_str());
    for (size_t i = 1; i < urls.size(); ++i) std::printf("ibrac: also at %s\n", urls[i].c_str());
    std::fflush(stdout);
  };
  if (cli.verbose) {
    options.log = [](const std::string& line) {
      std::fprintf(stderr, "ibrac: %s\n", line.c_str());
    };
  }
  return server::serve(options);
}

const bool registered = register_command(
    {60, [](CLI::App& app) -> std::function<int()> {
       auto cli = std::make_shared<ServeCli>();
       CLI::App* sub = app.add_subcommand(
           "serve", "Serve the web client and stream IBRAC frames to browsers over a WebSocket");
       sub->footer(
           "Open the printed address in a browser: drag to orbit, wheel to zoom, right- or\n"
           "shift-drag to pan, 'r' to reset. Each browser gets its own camera and references.\n"
           "Examples:\n"
           "  ibrac serve\n"
           "  ibrac serve --scene data/brainsmall.den --scene builtin:mesh --port 8080\n"
           "  ibrac serve --port 0      (any free port; the address is printed)");
       add_scene_options(sub, &cli->scene);
       // The shared --scene takes one scene; serve takes several, so it gets its own option.
       sub->remove_option(sub->get_option("--scene"));
       sub->add_option(
              "--scene", cli->scenes,
              wrap_help("What to serve, repeatable: builtin:volume, builtin:mesh or a data "
                        "file (see `ibrac render --help`). The page can switch between "
                        "several. Default: builtin:volume"))
           ->type_name("SCENE")
           ->allow_extra_args(false)
           ->group("Scene");
       const char* net = "Network";
       sub->add_option(
              "--bind", cli->bind,
              wrap_help("Address to listen on; 0.0.0.0 or :: to accept other machines (then "
                        "the machine's own addresses and localhost are printed to "
                        "open). Default: 127.0.0.1"))
           ->type_name("ADDR")
           ->group(net);
       sub->add_option(
              "--port", cli->port,
              wrap_help("TCP port, 0..65535; 0 picks a free one and prints it. Default: 8080"))
           ->type_name("N")
           ->group(net);
       sub->add_option("--max-sessions", cli->max_sessions,
                       wrap_help("Browsers connected at once; more are refused (HTTP 503). "
                                 "Default: 16"))
           ->type_name("N")
           ->group(net);
       sub->add_option("--max-message-rate", cli->max_message_rate,
                       wrap_help("Messages a browser may send per second (the page sends at "
                                 "most one per displayed frame); more close its session "
                                 "(code 1008). Default: 500"))
           ->type_name("N")
           ->check(in_words(CLI::Range(1, 1000000)))
           ->group(net);
       sub->add_option("--idle-timeout", cli->idle_timeout,
                       wrap_help("Close a session whose browser has sent nothing for this "
                                 "many seconds; 0: never. Default: 600"))
           ->type_name("S")
           ->check(in_words(CLI::Range(0, 86400)))
           ->group(net);
       sub->add_option("--max-session-memory", cli->max_session_memory,
                       wrap_help("Memory one browser's session may need, in MiB: its "
                                 "references and codec state, which grow with --size (about "
                                 "32 bytes per pixel for the ibrac transport, 64 and 8 MiB "
                                 "for a video one). A --size whose sessions would need more "
                                 "is refused at start. Default: 1024"))
           ->type_name("MIB")
           ->check(in_words(CLI::Range(int64_t{1}, int64_t{1} << 20)))
           ->group(net);
       sub->add_option("--token", cli->token,
                       wrap_help("Access token the page and every WebSocket must carry "
                                 "(?token=T; 16..256 characters of A-Z a-z 0-9 . _ ~ -). "
                                 "Default: none on loopback; on any other --bind a random "
                                 "128-bit one, printed in the address"))
           ->type_name("T")
           ->group(net);
       sub->add_flag("--no-token", cli->no_token,
                     wrap_help("Require no access token even on a non-loopback --bind "
                               "(a warning says so): anyone who reaches the port connects"))
           ->group(net);
       sub->add_option(
              "--web-root", cli->web_root,
              wrap_help("Serve the client's files from this folder instead of the copies "
                        "built into the binary (for working on the page). Default: built in"))
           ->type_name("DIR")
           ->group(net);
       const char* video = "Transport";
       sub->add_option(
              "--transport", cli->transport,
              wrap_help("How frames reach the browser: av1, vp9 or h264 (IBRAC builds each "
                        "frame, a video codec compresses it, the page decodes it with "
                        "WebCodecs), ibrac (the IBRAC stream itself), or auto: the first of "
                        "av1, vp9, h264 the browser decodes, else ibrac. Default: auto"))
           ->type_name("T")
           ->check(in_words(CLI::IsMember({"auto", "av1", "vp9", "h264", "ibrac"})))
           ->group(video);
       sub->add_option("--crf", cli->crf,
                       wrap_help("Video transports: constant quality on the codec's own scale "
                                 "(as ffmpeg names it: 0..63 for av1 and vp9, 0..51 for "
                                 "h264, which auto then leaves out above 51; lower is "
                                 "better). Default: the codec's"))
           ->type_name("N")
           ->check(in_words(CLI::Range(0, 63)))
           ->group(video);
       sub->add_option("--max-bitrate", cli->max_bitrate,
                       wrap_help("Video transports: cap on the stream's bit rate, bits per "
                                 "second (0: none). Default: 0"))
           ->type_name("BPS")
           ->check(in_words(CLI::NonNegativeNumber))
           ->group(video);
       sub->add_option("--preview-scale", cli->preview_scale,
                       wrap_help("Video transports: send the preview depth at 1/N of the width "
                                 "and height (N = 1, 2, 4 or 8), which the page upsamples for "
                                 "its instant preview. Default: " +
                                 std::to_string(kDefaultPreviewScale)))
           ->type_name("N")
           ->check(in_words(CLI::IsMember({1, 2, 4, 8})))
           ->group(video);
       sub->add_option("--preview-spacing", cli->preview_spacing,
                       wrap_help("Video transports: send a new reference's depth only when the "
                                 "client's preview reference is more than this many degrees "
                                 "from it (0: every reference). Default: " +
                                 std::to_string(static_cast<int>(kDefaultPreviewSpacing))))
           ->type_name("DEG")
           ->check(within(0.0, 360.0))
           ->group(video);
       sub->add_option("--rest-ms", cli->rest_ms,
                       wrap_help("When the camera has not moved for this long, send the exact "
                                 "full render of the view (lossless); 0: never. Default: 300"))
           ->type_name("MS")
           ->check(in_words(CLI::Range(0, 60000)))
           ->group(video);
       sub->add_option("--background-references", cli->background_references,
                       wrap_help("on: a new reference is rendered beside the P-frames, which go "
                                 "on from the current one until it is ready, so no frame of a "
                                 "drag waits for a full render; off: the frame that needs it "
                                 "waits; idle (with --references-ahead on): the next reference "
                                 "ahead of a drag is rendered "
                                 "beforehand in the cores' idle time, at the lowest OS priority "
                                 "and never while a frame is encoded, and the frame that needs "
                                 "it renders only what is left (with spare time, nothing); "
                                 "auto: on from " +
                                 std::to_string(server::kBackgroundReferencesMinThreads) +
                                 " hardware threads (this machine has " +
                                 std::to_string(std::thread::hardware_concurrency()) +
                                 "), below: idle for the video transports, off for ibrac, "
                                 "where a render at normal priority has no spare core and slows "
                                 "the P-frames beside it (docs/results.md). Default: auto"))
           ->type_name("on|off|idle|auto")
           ->check(in_words(CLI::IsMember({"on", "off", "idle", "auto"})))
           ->group(video);
       sub->add_option("--references-ahead", cli->references_ahead,
                       wrap_help("on: new references are rendered ahead of a drag, where the "
                                 "camera's recent motion goes. With background references, the "
                                 "ibrac transport: the next one before the camera needs it "
                                 "(--max-angle beyond it), replaced when the motion turns. "
                                 "Without them: the frame that needs one "
                                 "still waits for it, but it is rendered half of --max-angle "
                                 "ahead once the camera is half of --max-angle from the last, so "
                                 "every frame lies within half of --max-angle of its reference "
                                 "(fewer pixels ray-cast, better frames, as many full renders). "
                                 "off: a reference is rendered for the camera whose frame wants "
                                 "one. Default: on"))
           ->type_name("on|off")
           ->check(in_words(CLI::IsMember({"on", "off"})))
           ->group(video);
       sub->add_option(
              "--references", cli->references,
              wrap_help("The ibrac transport: references each browser holds, 1..8. A P-frame "
                        "is predicted from the nearest of them and from the next nearest too "
                        "when it lies within --max-angle (its disocclusions covered by the "
                        "other); a camera that comes back near a held reference reuses it "
                        "instead of a new full render. More than 1 excludes "
                        "--derived-references and --iframe-interval. Default: " +
                        std::to_string(kDefaultServeReferences)))
           ->type_name("N")
           ->check(in_words(CLI::Range(1, 8)))
           ->group(video);
       sub->add_flag("-v,--verbose", cli->verbose,
                     wrap_help("Log sessions and every frame sent to stderr"))
           ->group(net);
       // The codec options of `ibrac encode`; here they are each session's start values (the page
       // changes the tolerance).
       add_codec_options(sub, &cli->codec, CodecUse::kInteractive);
       for (const char* name :
            {"--tolerance", "--max-residual", "--max-angle", "--iframe-interval", "--depth-bits",
             "--near", "--second-reference", "--derived-references"})
         sub->get_option(name)->group("Codec (each session's start values)");
       return [cli] {
         if (Status s = check_serve_cli(*cli); !s.ok()) return report(s, kExitUsage);
         return report(run_serve(*cli), kExitFailure);
       };
     }});

}  // namespace
}  // namespace ibrac::cli
