// The web server of `ibrac serve`: HTTP for the browser client's files and a WebSocket at /ws
// that streams IBRAC frames (docs/protocol.md). Beast and Asio stay inside web_server.cpp; this
// header is all that other code sees.
//
// Promises: one session per WebSocket connection, each with its own Encoder (camera and
// references); the scenes' renderers are shared read-only. Encoding runs on worker threads
// shared fairly by render work (fair_scheduler.h), never on the I/O thread, and each session holds
// at most one pending request (the newest camera wins) and at most one frame waiting for the
// socket, so a slow or vanished client costs only its own session. Every frame a session sends is
// decodable from what it sent before. Bad client input gets an error message or a close with a
// reason, never a crash.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "base/status.h"
#include "encoder/encoder.h"
#include "render/model_renderer.h"
#include "server/protocol.h"
#include "server/session_stream.h"

namespace ibrac::server {

struct ServedScene {
  std::string name;  // as given on the command line; the client selects scenes by it
  std::shared_ptr<const ModelRenderer> renderer;
};

struct ServeOptions {
  std::string bind = "127.0.0.1";
  int port = 8080;  // 0: any free port (on_listening tells which)
  int width = 512, height = 512;
  std::vector<ServedScene> scenes;  // at least one; the first is every session's start
  EncoderConfig codec;              // tolerance is each session's start value
  // Video transports a client may get, in the server's order (--transport; protocol.md 2.1);
  // empty: the IBRAC stream for everyone.
  std::vector<Transport> transports = {Transport::kAv1, Transport::kVp9, Transport::kH264};
  VideoSettings video;
  // A camera unchanged for this long gets a lossless full render (0: never).
  int rest_ms = 300;
  std::string web_root;   // empty: the client files embedded in the binary
  int max_sessions = 16;  // WebSocket connections at once; more get HTTP 503
  // The access token every WebSocket request and every file but the page's own must carry
  // (`?token=`; server/access.h); empty: none is required.
  std::string token;
  // Client messages a session may send per second (a burst of as many is allowed); more:
  // the session is closed with code 1008 (docs/security.md section 6).
  int max_message_rate = 500;
  // A session with no client message for this long is closed with code 1000; 0: never.
  int idle_timeout_s = 600;
  // The memory a session of any allowed transport may need at this image size
  // (server/session_memory.h); serve() refuses to start beyond it.
  int64_t max_session_memory_mib = 1024;
  int encode_threads = 0;  // sessions encoded at the same time; 0: number of cores
  // New references rendered off the critical path while P-frames go on from the current one
  // (--background-references; docs/architecture.md); off: the frame that needs a new reference
  // waits for its full render, as before.
  bool background_references = true;
  // Without them: the references ahead of a drag rendered on the cores' idle time beforehand
  // (--background-references idle; server/idle_references.h), the frame that needs one
  // finishing only what is left of it: for the video transports, and for the ibrac transport
  // too with idle_references_ibrac (where, on 2 cores, it was measured slower: docs/results.md,
  // "References on the idle cores").
  bool idle_references = false;
  bool idle_references_ibrac = false;
  // References rendered ahead of the camera's recent motion (--references-ahead;
  // server/references_ahead.h): with background references, the next one before the reference
  // policy needs it; without them, a video transport's due reference half of --max-angle ahead
  // (kForegroundDueFraction). Off: rendered for the camera whose frame wanted one.
  bool references_ahead = true;
  // Called once the socket listens, with the URL to open ("http://127.0.0.1:8080/").
  std::function<void(const std::string& url)> on_listening;
  // Connection events and per-frame lines; null: silent.
  std::function<void(const std::string& line)> log;
};

// `--background-references auto`: on from this many hardware threads. On 2 cores the render
// has no spare core and slows every P-frame beside it (docs/results.md, session 6: 0 of 60
// steps waited, but the median went from 114 to 139-179 ms and the bytes up 21%).
inline constexpr unsigned kBackgroundReferencesMinThreads = 4;
// "on", "off", "idle" or "auto" (on from kBackgroundReferencesMinThreads `hardware_threads`).
inline bool background_references_enabled(std::string_view mode, unsigned hardware_threads) {
  if (mode == "auto") return hardware_threads >= kBackgroundReferencesMinThreads;
  return mode == "on";
}
// "idle", or "auto" below kBackgroundReferencesMinThreads `hardware_threads`: the video
// transports' references ahead rendered on the idle cores (docs/results.md, "References on the
// idle cores"); the ibrac transport's only with "idle" (ibrac_too).
inline bool idle_references_enabled(std::string_view mode, unsigned hardware_threads,
                                    bool ibrac_too = false) {
  if (mode == "auto") return !ibrac_too && hardware_threads < kBackgroundReferencesMinThreads;
  return mode == "idle";
}

// The checks of serve() that need no scene: --port, --max-sessions, --bind, and a --web-root
// that is a directory. Errors name the option, so the CLI checks them before loading scenes.
Status check_serve_options(const ServeOptions& options);

// Serves until SIGINT or SIGTERM, then closes every session and returns Ok. Fails when the
// options are unusable or the address cannot be bound.
Status serve(const ServeOptions& options);

}  // namespace ibrac::server
