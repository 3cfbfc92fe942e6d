// The only translation unit that includes Beast (it takes most of a minute to compile): the
// listener, the HTTP file server and the WebSocket sessions. The protocol's messages are built
// and parsed in protocol.cpp, the files found in static_files.cpp.
//
// Threads: one I/O thread runs every socket, each connection on its own strand. Encoding runs on
// the worker threads of a FairScheduler (fair_scheduler.h: render time shared between sessions,
// first frames of new sessions in one shared lane); a session queues at most one job at a time
// and gets the result back on its strand. Per session the state is a single pending request
// (`desired_`: the newest camera and controls, merged), one job in flight, and a write queue that
// holds at most one frame: the next job starts only when the previous frame has been handed to the
// socket. So nothing grows without bound, a client that stops reading only stalls itself (and is
// dropped by the idle timeout), and since no frame is ever dropped after encoding, every P-frame's
// reference has been sent (docs/protocol.md section 5).
#include "server/web_server.h"

#include <atomic>
#include <boost/asio/co_spawn.hpp>
#include <boost/asio/detached.hpp>
#include <boost/asio/io_context.hpp>
#include <boost/asio/ip/tcp.hpp>
#include <boost/asio/post.hpp>
#include <boost/asio/redirect_error.hpp>
#include <boost/asio/signal_set.hpp>
#include <boost/asio/steady_timer.hpp>
#include <boost/asio/strand.hpp>
#include <boost/asio/use_awaitable.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/http.hpp>
#include <boost/beast/websocket.hpp>
#include <chrono>
#include <deque>
#include <exception>
#include <filesystem>
#include <limits>
#include <mutex>
#include <system_error>
#include <thread>

#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "base/view_change.h"
#include "render/shared_arena.h"
#include "server/access.h"
#include "server/background_references.h"
#include "server/fair_scheduler.h"
#include "server/first_frame_cache.h"
#include "server/frame_header.h"
#include "server/idle_references.h"
#include "server/protocol.h"
#include "server/references_ahead.h"
#include "server/render_charge.h"
#include "server/session_memory.h"
#include "server/slice_protocol.h"
#include "server/static_files.h"
#include "volume/volume_renderer.h"

namespace ibrac::server {
namespace {

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace http = beast::http;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using Executor = asio::strand<asio::io_context::executor_type>;
using namespace std::chrono_literals;

constexpr auto kHttpTimeout = 30s;
// WebSocket: pings after half of this without traffic; closed when nothing comes back.
constexpr auto kIdleTimeout = 60s;
constexpr auto kHandshakeTimeout = 30s;
// Unsent messages a session may accumulate (error replies to a client that is not reading)
// before it is disconnected.
constexpr size_t kMaxQueuedMessages = 64;
// On SIGINT/SIGTERM: time the sessions get to send their close frames.
constexpr auto kShutdownGrace = 500ms;
// With references in the background, a P-frame from the old reference is sent unless R_I
// leaves more than this fraction of the pixels to R_M: then a new reference is rendered in its
// place (the client waits for it). A possible hit costs R_M about three average pixels
// (render_charge.h), so such a P-frame would cost two thirds of the full render it defers; at
// 0.4 (until session 9) it cost more than one, and eight clients that jumped to new views got
// P-frames of 0.16-0.40 for 30 s while their references rendered (docs/results.md).
constexpr double kDeferredResidualLimit = 0.2;

class WsSession;

struct Outgoing {
  enum Kind { kText, kBinary, kClose } kind = kText;
  std::string data;
  // A frame's last message, its binary half or the hash that follows it (section 3.7): counts
  // against the one-frame limit.
  bool ends_frame = false;
  websocket::close_reason reason;
  bool ends_slice = false;  // the binary half of a slice (one slice in the queue at a time)
};

Outgoing text(std::string s) {
  return {Outgoing::kText, std::move(s), false, {}};
}
Outgoing binary(const std::vector<uint8_t>& b, bool ends_frame) {
  return {Outgoing::kBinary, std::string(b.begin(), b.end()), ends_frame, {}};
}

struct Server {
  explicit Server(const ServeOptions& o)
      : opts(o),
        workers(o.encode_threads > 0
                    ? o.encode_threads
                    : static_cast<int>(std::max(2u, std::thread::hardware_concurrency()))),
        arena(o.codec.threads) {
    if (o.background_references)
      backgrounds = std::make_unique<BackgroundReferences>(
          workers, arena,
          o.log ? [this](const std::string& line) { log(line); }
                : std::function<void(const std::string&)>());
    else if (o.idle_references && o.references_ahead)
      idle = std::make_unique<IdleReferences>(
          static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  }

  void log(const std::string& line) const {
    if (opts.log) opts.log(line);
  }

  const ServeOptions& opts;
  std::vector<SceneInfo> scene_infos;
  std::vector<OrbitView> default_views;  // per scene
  // Per scene: its volume renderer (null for meshes) and that volume's value histogram.
  std::vector<const VolumeRenderer*> volumes;
  std::vector<std::vector<double>> histograms;
  std::vector<Transport> transports;  // the allowed video transports this build streams
  asio::io_context ioc{1};
  // The references ahead rendered on the idle cores (--background-references idle); null
  // otherwise. Before `workers`, whose jobs use it: it is destroyed after their threads end.
  std::unique_ptr<IdleReferences> idle;
  FairScheduler workers;
  // R_I and R_M of every session run on this one arena: at most its concurrency (all cores)
  // threads do work, however many workers encode at once (docs/architecture.md, "Threads").
  SharedArena arena;
  // New references rendered off the sessions' critical path (--background-references); null
  // when off.
  std::unique_ptr<BackgroundReferences> backgrounds;
  // Sessions that start the same way (first_frame_cache.h), per frame header format: [1] for
  // the binary one (docs/protocol.md 3.5), which changes the messages.
  FirstFrameCache<Outgoing> first_frames[2];
  tcp::acceptor acceptor{ioc};
  std::atomic<int> sessions{0};
  std::atomic<uint64_t> next_session_id{1};
  std::mutex live_mu;
  std::vector<std::weak_ptr<WsSession>> live;
};

// Completion of a detached coroutine: an exception costs that connection, never the server.
auto log_exception(Server& s, const char* what) {
  return [&s, what](std::exception_ptr e) {
    if (!e) return;
    try {
      std::rethrow_exception(e);
    } catch (const std::exception& ex) {
      s.log(std::string(what) + ": " + ex.what());
    }
  };
}

// What the session should show next: every client message updates it, the next job takes a
// snapshot. This single slot is the whole request queue.
struct Desired {
  std::optional<int64_t> id;
  int scene = 0;
  double tolerance = 0;
  OrbitView view;
  bool restart = true;  // a new stream (sequence header, then an I-frame) is due
  bool dirty = true;    // a frame is due
  bool key = false;     // the client asked for a fresh decoding point (a key frame)
  int crf = -1;         // video transports: the codec's constant quality (-1: its default)
  // The page's transfer function for a volume scene; null: the scene's own (its --tf).
  std::shared_ptr<const TransferFunction> tf;
  std::optional<ClipSettings> clip;  // the page's clip; none: the scene's own (its --clip-*)
};

class WsSession : public std::enable_shared_from_this<WsSession> {
 public:
  WsSession(Server& server, beast::tcp_stream stream, std::string peer, Transport transport)
      : server_(server),
        ws_(std::move(stream)),
        strand_(ws_.get_executor().target<Executor>() ? *ws_.get_executor().target<Executor>()
                                                      : asio::make_strand(server.ioc)),
        rest_timer_(strand_),
        idle_timer_(strand_),
        id_(server.next_session_id++),
        peer_(std::move(peer)),
        transport_(transport),
        lane_(server.workers.add_lane()),
        slice_lane_(server.workers.add_lane()),
        background_lane_(server.workers.add_background_lane(lane_)) {
    ++server_.sessions;
    desired_.tolerance = server_.opts.codec.tolerance;
    desired_.crf = server_.opts.video.crf;
    desired_.view = server_.default_views[0];
    budget_ = server_.opts.max_message_rate;
    budget_time_ = std::chrono::steady_clock::now();
  }
  ~WsSession() {
    --server_.sessions;
    // A session's references and codec state are megabytes, freed by whichever thread drops
    // the session last; glibc keeps such memory in that thread's arena instead of giving it
    // back, so after a load the server's RSS would stay near its peak (measured: bench-load,
    // docs/results.md). Give it back when a session ends, which is rare.
    if (background_) background_->cancel = true;
    if (idle_) IdleReferences::cancel(*idle_);
    stream_.reset();
#ifdef __GLIBC__
    malloc_trim(0);
#endif
  }

  static asio::awaitable<void> run(std::shared_ptr<WsSession> self,
                                   http::request<http::string_body> req) {
    co_await self->run_impl(std::move(req));
  }

  // SIGINT/SIGTERM: a close frame after whatever is being written.
  void shutdown() {
    if (!open_) return;
    Outgoing m;
    m.kind = Outgoing::kClose;
    m.reason = websocket::close_reason(websocket::close_code::going_away, "server shutting down");
    push(std::move(m));
  }

  const Executor& strand() const {
    return strand_;
  }

 private:
  asio::awaitable<void> run_impl(http::request<http::string_body> req) {
    beast::error_code ec;
    ws_.set_option(websocket::stream_base::timeout{kHandshakeTimeout, kIdleTimeout, true});
    ws_.set_option(websocket::stream_base::decorator(
        [](websocket::response_type& res) { res.set(http::field::server, "ibrac"); }));
    ws_.read_message_max(kMaxClientMessageBytes);
    ws_.auto_fragment(false);
    binary_frame_header_ = client_wants_binary_frame_header(req.target());
    hash_after_ = client_wants_hash_after(req.target());
    co_await ws_.async_accept(req, asio::redirect_error(asio::use_awaitable, ec));
    if (ec) co_return;
    open_ = true;
    {
      std::lock_guard lock(server_.live_mu);
      std::erase_if(server_.live, [](const std::weak_ptr<WsSession>& w) { return w.expired(); });
      server_.live.push_back(weak_from_this());
    }
    server_.log("session " + std::to_string(id_) + " from " + peer_ + " opened, transport " +
                transport_name(transport_));
    push(text(hello_message(server_.scene_infos, server_.opts.width, server_.opts.height,
                            binary_frame_header_, hash_after_)));
    maybe_encode();
    arm_idle_timer();

    beast::flat_buffer buffer;
    for (;;) {
      co_await ws_.async_read(buffer, asio::redirect_error(asio::use_awaitable, ec));
      if (ec) break;
      if (closing_) {
        // A close is on its way; what the client still sends is read and dropped.
      } else if (!take_message_budget()) {
        close_with(
            websocket::close_code::policy_error,
            "more than " + std::to_string(server_.opts.max_message_rate) + " messages per second");
      } else if (ws_.got_text()) {
        arm_idle_timer();
        on_text(beast::buffers_to_string(buffer.data()));
      } else {
        send_error(std::nullopt, "binary messages are not accepted: send JSON text");
      }
      buffer.consume(buffer.size());
    }
    open_ = false;
    drop_queued_job();
    rest_timer_.cancel();
    idle_timer_.cancel();
    // The message being written (if any) stays: its buffer is in use until the write ends.
    while (outq_.size() > (writing_ ? 1u : 0u)) outq_.pop_back();
    const websocket::close_reason& r = ws_.reason();
    std::string why = ec.message();
    if (ec == websocket::error::closed)
      why = r.code ? "closed by the client (code " + std::to_string(r.code) + ")"
                   : "closed by the client";
    server_.log("session " + std::to_string(id_) + " ended: " + why);
  }

  void on_text(const std::string& message) {
    ClientMessage m;
    const Status st = parse_client_message(message, &m);
    if (!st.ok()) return send_error(m.id, st.message());
    const ServedScene& scene = server_.opts.scenes[static_cast<size_t>(desired_.scene)];
    switch (m.type) {
      case ClientMessageType::kCamera: {
        const Status v = check_view(m.view, scene.renderer->bounds());
        if (!v.ok()) return send_error(m.id, "camera: " + v.message());
        if (!same_view(desired_.view, m.view)) hold_rest();
        desired_.view = m.view;
        break;
      }
      case ClientMessageType::kTolerance:
        desired_.tolerance = m.tolerance;
        desired_.restart = true;
        break;
      case ClientMessageType::kScene: {
        const auto& list = server_.opts.scenes;
        size_t i = 0;
        while (i < list.size() && list[i].name != m.scene) ++i;
        if (i == list.size()) return send_error(m.id, "scene: no scene of that name is served");
        desired_.scene = static_cast<int>(i);
        desired_.view = server_.default_views[i];
        desired_.tf = nullptr;  // each scene starts with its own transfer function and clip
        desired_.clip.reset();
        desired_.restart = true;
        break;
      }
      case ClientMessageType::kReset:
        desired_.view = server_.default_views[static_cast<size_t>(desired_.scene)];
        desired_.restart = true;
        break;
      case ClientMessageType::kKeyframe:
        desired_.key = true;
        break;
      case ClientMessageType::kQuality:
        if (transport_ == Transport::kIbrac)
          return send_error(m.id, "quality: only in a video transport (this session's is ibrac)");
        if (transport_ == Transport::kH264 && m.crf > 51)
          return send_error(m.id, "quality: 'crf' must be 0..51 for h264");
        desired_.crf = m.crf;
        desired_.restart = true;
        break;
      case ClientMessageType::kTransferFunction:
        if (!server_.volumes[static_cast<size_t>(desired_.scene)])
          return send_error(m.id, "transfer_function: the scene is a mesh, which has none");
        // A scene change for the codec: a new stream, so no pixel of the old one survives.
        desired_.tf = std::make_shared<const TransferFunction>(std::move(m.tf));
        desired_.restart = true;
        break;
      case ClientMessageType::kClip:
        // A scene change for the codec too: references of the unclipped model must go.
        desired_.clip = m.clip;
        desired_.restart = true;
        break;
      case ClientMessageType::kSlice:
        return on_slice_request(m);
    }
    if (m.type != ClientMessageType::kCamera) hold_rest();
    desired_.id = m.id;
    desired_.dirty = true;
    // A rest frame is optional: what the client asks for now must not wait for its render.
    if (rest_running_) cancel_rest_ = true;
    maybe_encode();
  }

  // Section 4.5. Not a frame request: the answer comes on its own, beside the frames. Checked
  // here so that a bad request is answered at once; then it waits in its orientation's slot
  // (the newest request of each orientation wins) until no other slice is queued, so that a
  // client asking faster than it reads holds at most one slice in the server.
  void on_slice_request(const ClientMessage& m) {
    const VolumeRenderer* volume = server_.volumes[static_cast<size_t>(desired_.scene)];
    if (!volume) return send_error(m.id, "slice: the scene is a mesh, which has no slices");
    StatusOr<SliceGeometry> g =
        slice_geometry(volume->world_orientation(), volume->data().grid, m.slice, m.slice_position);
    if (!g.ok()) return send_error(m.id, "slice: " + g.status().message());
    pending_slices_[static_cast<int>(m.slice)] = SliceJob{m.id, desired_.scene, m.slice_position};
    maybe_slice();
  }

  void maybe_slice() {
    if (!open_ || closing_ || slicing_ || slice_unsent_) return;
    for (int i = 0; i < 3; ++i) {
      if (!pending_slices_[i]) continue;
      const SliceJob job = *pending_slices_[i];
      const auto o = static_cast<SliceOrientation>(i);
      pending_slices_[i].reset();
      slicing_ = true;
      // Copying a slice out of a large volume takes milliseconds: not on the I/O thread.
      // Its own lane: a slice neither waits for the session's frame nor holds it up.
      server_.workers.submit(slice_lane_, false, [self = shared_from_this(), job, o] {
        std::vector<Outgoing> out;
        const VolumeRenderer& v = *self->server_.volumes[static_cast<size_t>(job.scene)];
        StatusOr<SliceReply> r = make_slice_reply(v, job.id, job.scene, o, job.position);
        const double charge = r.ok() ? slice_charge(r->values.size()) : 0.0;
        if (r.ok()) {
          out.push_back(text(slice_message(*r, v)));
          out.push_back(binary(slice_payload(*r), false));
          out.back().ends_slice = true;
        } else {
          out.push_back(text(error_message(job.id, "slice: " + r.status().message())));
        }
        asio::post(self->strand_, [self, out = std::move(out)]() mutable {
          self->slicing_ = false;
          for (Outgoing& m : out) {
            if (m.ends_slice) self->slice_unsent_ = true;
            self->push(std::move(m));
          }
          self->maybe_slice();
        });
        return charge;
      });
      return;
    }
  }

  // A token bucket of max_message_rate tokens, refilled at that many per second.
  bool take_message_budget() {
    const double rate = server_.opts.max_message_rate;
    const auto now = std::chrono::steady_clock::now();
    const double seconds = std::chrono::duration<double>(now - budget_time_).count();
    budget_time_ = now;
    budget_ = std::min(rate, budget_ + seconds * rate);
    if (budget_ < 1) return false;
    budget_ -= 1;
    return true;
  }

  // A close frame with this reason after what is being written; the session then ends.
  void close_with(websocket::close_code code, const std::string& why) {
    if (closing_ || !open_) return;
    closing_ = true;
    server_.log("session " + std::to_string(id_) + ": closing: " + why);
    drop_queued_job();
    Outgoing m;
    m.kind = Outgoing::kClose;
    m.reason = websocket::close_reason(code, why);
    // Unsent replies and frames are dropped: the client is told why it is closed at once.
    while (outq_.size() > (writing_ ? 1u : 0u)) outq_.pop_back();
    push(std::move(m));
  }

  // --idle-timeout after the client's last message the session is closed.
  void arm_idle_timer() {
    const int seconds = server_.opts.idle_timeout_s;
    if (seconds <= 0 || !open_) return;
    idle_timer_.expires_after(std::chrono::seconds(seconds));
    idle_timer_.async_wait([self = shared_from_this(), seconds](beast::error_code ec) {
      if (ec) return;  // re-armed or closed
      self->close_with(websocket::close_code::normal,
                       "idle: no message for " + std::to_string(seconds) + " s");
    });
  }

  void send_error(std::optional<int64_t> id, const std::string& message) {
    if (outq_.size() >= kMaxQueuedMessages) {
      // The client sends faster than it reads our replies: drop the connection (a graceful
      // close would queue behind the very writes that do not drain).
      server_.log("session " + std::to_string(id_) + ": too many unread replies, disconnecting");
      beast::error_code ignored;
      beast::get_lowest_layer(ws_).socket().close(ignored);
      open_ = false;
      drop_queued_job();
      return;
    }
    push(text(error_message(id, message)));
  }

  // The session will send no more frames: a job of it that has not started is dropped, so a
  // client that vanished or was closed for garbage before its first frame costs no render.
  // (A job already running finishes; on_job_done then finds the session closed.) The render in
  // the background or on the idle cores is left to ~WsSession, which cancels it: the running
  // job may be taking or replacing it, and this runs on the strand, beside that job.
  void drop_queued_job() {
    server_.workers.cancel(slice_lane_);
    server_.workers.cancel(background_lane_);
    if (!encoding_) return;
    if (server_.workers.cancel(lane_) > 0)
      server_.log("session " + std::to_string(id_) + ": dropped its queued frame");
  }

  static bool same_view(const OrbitView& a, const OrbitView& b) {
    return a.azimuth == b.azimuth && a.elevation == b.elevation && a.distance == b.distance &&
           a.target == b.target && a.fov == b.fov;
  }

  // A request changes what the client will show: no rest frame until its frame has been sent.
  void hold_rest() {
    rest_due_ = false;
    rest_timer_.cancel();
  }

  // --rest-ms after the frame of the newest request has gone into the socket (with no newer
  // request since), the session sends a lossless full render of the view it rests at, unless
  // the frame on the client is one already. Counting from the frame sent, not from the camera
  // received, matters under load: a client that waits longer than --rest-ms for each frame is
  // still moving, and a rest frame started then was cancelled by its next camera (measured by
  // bench-load: half of all encodes were such cancelled rest frames, and each camera then
  // waited behind one in the worker queue).
  void arm_rest_timer() {
    rest_due_ = false;
    if (server_.opts.rest_ms <= 0 || !open_) return;
    rest_timer_.expires_after(std::chrono::milliseconds(server_.opts.rest_ms));
    rest_timer_.async_wait([self = shared_from_this()](beast::error_code ec) {
      if (ec) return;  // re-armed or closed
      self->rest_due_ = true;
      self->maybe_encode();
    });
  }

  void maybe_encode() {
    if (!open_ || closing_ || encoding_ || frames_unsent_ > 0) return;
    bool rest = false;
    if (!desired_.dirty) {
      // Idle: only a due rest frame, and only if what the client shows is not exact yet.
      if (!rest_due_ || last_exact_) return;
      rest = true;
    }
    rest_due_ = rest_due_ && !rest;
    Job job{desired_.id,   desired_.scene,   desired_.tolerance, desired_.crf,
            desired_.view, desired_.restart, desired_.key,       rest,
            desired_.tf,   desired_.clip};
    desired_.dirty = false;
    desired_.restart = false;
    desired_.key = false;
    encoding_ = true;
    rest_running_ = rest;
    cancel_rest_ = false;
    // Until its first frame, the session's job waits in the start lane that all new sessions
    // share (fair_scheduler.h).
    server_.workers.submit(lane_, !started_, [self = shared_from_this(), job] {
      const IdleReferences::Busy busy(self->server_.idle.get());  // no idle rows beside it
      std::vector<Outgoing> out;
      double charge = 0;
      try {
        std::optional<uint32_t> hash_due;
        self->server_.arena.execute([&] { out = self->encode_job(job, &charge, &hash_due); });
        if (hash_due) {
          // Section 3.7: the frame goes now; its hash (the server's own decode of a video
          // packet, or the hash of the derived frame) is computed while it travels.
          asio::post(self->strand_, [self, sent = std::move(out)]() mutable {
            self->on_job_output(std::move(sent));
          });
          out.clear();
          self->server_.arena.execute([&] { out = self->hash_job(job, *hash_due); });
        }
      } catch (const std::exception& e) {
        out = {text(error_message(job.id, std::string("server error: ") + e.what()))};
      }
      asio::post(self->strand_,
                 [self, out = std::move(out)]() mutable { self->on_job_done(std::move(out)); });
      return charge;
    });
  }

  struct Job {
    std::optional<int64_t> id;
    int scene;
    double tolerance;
    int crf;
    OrbitView view;
    bool restart;
    bool key;   // a fresh decoding point was asked for
    bool rest;  // the lossless rest frame of an unchanged view
    std::shared_ptr<const TransferFunction> tf;
    std::optional<ClipSettings> clip;
  };

  // The scene's renderer as the job's scene state asks (a volume with the page's transfer
  // function); the scene's own when the state is the default.
  StatusOr<std::shared_ptr<const ModelRenderer>> renderer_for(const Job& job) const {
    const size_t i = static_cast<size_t>(job.scene);
    std::shared_ptr<const ModelRenderer> r = server_.opts.scenes[i].renderer;
    if (job.tf && server_.volumes[i]) {
      IBRAC_ASSIGN_OR_RETURN(std::shared_ptr<const VolumeRenderer> v,
                             server_.volumes[i]->with_transfer_function(*job.tf));
      r = std::move(v);
    }
    if (job.clip) {
      IBRAC_ASSIGN_OR_RETURN(r, r->with_clip(*job.clip));
    }
    return r;
  }

  // Worker thread, after encode_job. Section 3.7: the messages that follow a frame sent with
  // `hash_follows`: its hash (and an error, should the server's own check have failed: hash 0 then,
  // which no decode matches, so the client asks for a key frame, which the stream sends next).
  std::vector<Outgoing> hash_job(const Job& job, uint32_t frame_number) {
    std::vector<Outgoing> out;
    StatusOr<std::string> hash = stream_->finish_hash();
    if (!hash.ok()) {
      out.push_back(text(error_message(job.id, hash.status().message())));
      stream_->request_key_frame();
    }
    out.push_back(
        binary(binary_hash_message(frame_number, hash.ok() ? *hash : std::string(16, '0')), true));
    if (server_.opts.log && hash.ok())
      server_.log("session " + std::to_string(id_) + " frame " + std::to_string(frame_number) +
                  " hash " + *hash);
    return out;
  }

  // Worker thread. Only one job per session runs at a time, so stream_ needs no lock.
  // `*charge` receives the job's render work (render_charge.h); `*hash_due`, the number of the
  // frame whose hash follows it (section 3.7), for hash_job.
  std::vector<Outgoing> encode_job(const Job& job, double* charge,
                                   std::optional<uint32_t>* hash_due) {
    const ServeOptions& o = server_.opts;
    const ServedScene& scene = o.scenes[static_cast<size_t>(job.scene)];
    // The unasked first frame of a session that starts as the others do: copied, not rendered.
    const bool default_start = !stream_ && is_default_start(job);
    if (default_start) {
      std::vector<Outgoing> cached;
      if (first_frame_cache().get(transport_, &stream_, &cached)) {
        stream_renderer_ = scene.renderer;  // a default start has the scene's own
        stream_scene_ = job.scene;
        stream_tolerance_ = job.tolerance;
        exact_sent_ = o.codec.near == 0;  // an I-frame, lossless unless --near
        if (o.log) server_.log("session " + std::to_string(id_) + " frame 0 from the cache");
        return cached;
      }
    }
    std::vector<Outgoing> out;
    const bool new_stream = job.restart || !stream_ || job.scene != stream_scene_ ||
                            job.tolerance != stream_tolerance_ || job.tf != stream_tf_ ||
                            job.clip != stream_clip_;
    if (new_stream) {
      drop_background();  // its reference is of the old stream
      drop_idle();
      motion_.clear();
      EncoderConfig config = o.codec;
      config.tolerance = job.tolerance;
      config.ri_runner = server_.arena.runner();
      VideoSettings video = o.video;
      video.crf = job.crf;
      StatusOr<std::shared_ptr<const ModelRenderer>> renderer = renderer_for(job);
      if (!renderer.ok()) return {text(error_message(job.id, renderer.status().message()))};
      StatusOr<std::unique_ptr<SessionStream>> created =
          create_session_stream(transport_, *renderer, o.width, o.height, config, video);
      if (!created.ok()) return {text(error_message(job.id, created.status().message()))};
      stream_ = std::move(created.value());
      stream_renderer_ = *renderer;
      stream_scene_ = job.scene;
      stream_tolerance_ = job.tolerance;
      stream_tf_ = job.tf;
      stream_clip_ = job.clip;
      StreamInfo info;
      info.id = job.id;
      info.transport = transport_;
      info.codec = stream_->codec_string();
      info.crf = stream_->crf();
      info.max_bitrate = o.video.max_bitrate;
      info.scene_index = job.scene;
      info.scene = scene.name;
      info.width = o.width;
      info.height = o.height;
      info.config = config;
      info.bounds = stream_->bounds();
      info.default_view = server_.default_views[static_cast<size_t>(job.scene)];
      info.clip = (*renderer)->clip();
      if (const auto* volume = dynamic_cast<const VolumeRenderer*>(renderer->get())) {
        info.tf = &volume->transfer_function();
        info.histogram = &server_.histograms[static_cast<size_t>(job.scene)];
        info.volume_json = volume_info_json(*volume);
      }
      out.push_back(text(stream_message(info)));
      out.push_back(binary(stream_->sequence_header(), false));
    }
    StatusOr<Camera> camera = orbit_camera(job.view, o.width, o.height);
    if (!camera.ok()) {
      out.push_back(text(error_message(job.id, camera.status().message())));
      return out;
    }
    if (job.key) stream_->request_key_frame();
    // A default start's frame goes into the first-frame cache whole, with its hash.
    stream_->defer_hashes(hash_after_ && !default_start);
    StatusOr<SessionFrame> frame = job.rest ? rest_frame(*camera)
                                   : server_.backgrounds && !new_stream
                                       ? frame_with_background(job, *camera, &out, charge)
                                       : frame_in_foreground(job, *camera, new_stream, &out);
    if (frame.ok()) *charge += frame_charge(*frame, o.width, o.height);
    if (frame.ok() && !job.rest) plan_idle_reference();
    if (!frame.ok() && frame.status().code() == StatusCode::kCancelled) {
      if (o.log) server_.log("session " + std::to_string(id_) + ": rest frame cancelled");
      return out;  // the newer request is served next; the rest timer re-arms once it is sent
    }
    if (!frame.ok()) {
      out.push_back(text(error_message(job.id, frame.status().message())));
      return out;
    }
    push_frame(*frame, job.id, job.view, camera->position, &out);
    if (frame->hash_follows) *hash_due = frame->stats.frame;
    if (default_start) first_frame_cache().put(*stream_, out);
    return out;
  }

  // The messages of `frame`, answering request `id` with the frame for `view`.
  void push_frame(const SessionFrame& frame, std::optional<int64_t> id, const OrbitView& view,
                  const Vec3& eye, std::vector<Outgoing>* out) {
    const ServeOptions& o = server_.opts;
    FrameInfo info;
    info.id = id;
    info.stats = frame.stats;
    info.stats.bytes = frame.bytes.size();
    info.stats.bpp =
        8.0 * static_cast<double>(frame.bytes.size()) / (static_cast<double>(o.width) * o.height);
    info.hash = frame.hash;
    info.hash_follows = frame.hash_follows;
    info.view = view;
    info.kind = frame.kind;
    info.key = frame.key;
    info.rendered_fraction = frame.rendered_fraction;
    info.depth_bytes = frame.depth_bytes;
    info.video_encode_ms = frame.video_encode_ms;
    info.eye = eye;
    if (binary_frame_header_) {
      // Section 3.5: one binary message, the header then the records. A frame whose hash
      // follows ends with the hash message (section 3.7).
      out->push_back(binary(binary_frame_message(info, frame.bytes), !frame.hash_follows));
    } else {
      out->push_back(text(frame_message(info)));
      out->push_back(binary(frame.bytes, true));
    }
    last_frame_id_ = id;
    if (!frame.hidden) last_shown_frame_ = info.stats.frame;
    exact_sent_ = frame.kind == FrameKind::kExact && !frame.hidden;
    if (o.log) {
      const FrameStats& st = info.stats;
      const char* kind = frame.hidden                      ? "reference"
                         : frame.kind == FrameKind::kExact ? "exact"
                         : frame.kind == FrameKind::kVideo ? (frame.key ? "video key" : "video")
                                                           : "derived";
      char line[240];
      std::snprintf(line, sizeof line,
                    "session %llu frame %u %s %s %zu bytes rendered %.3f encode %.1f ms hash %s",
                    static_cast<unsigned long long>(id_), st.frame, frame_type_name(st.type), kind,
                    st.bytes, frame.rendered_fraction, st.encode_ms,
                    frame.hash_follows ? "follows" : frame.hash.c_str());
      std::string text = line;
      if (st.offered_references > 1) {
        // The second reference's policy (encoder/second_reference.h), for the benchmarks.
        char refs[200];
        std::snprintf(refs, sizeof refs,
                      " references %u of %u degrees %.2f %.2f walks %.2f %.2f ms first possible "
                      "%u ri %.2f rm %.2f ms",
                      st.references, st.offered_references, st.reference_degrees[0],
                      st.reference_degrees[1], st.reference_walk_ms[0], st.reference_walk_ms[1],
                      st.first_possible_hits, st.ri_ms, st.rm_ms);
        text += refs;
      }
      server_.log(text);
    }
  }

  // References in the background (docs/architecture.md): the frame for `camera` is predicted
  // from the reference the client has, whatever the reference policy says; when the policy
  // wants a new reference, it is rendered on BackgroundReferences while the P-frames go on,
  // and the first frame after it is ready sends it (IBRAC: a hidden I-frame in `out`, which
  // the client holds before the P-frame that names it) and is predicted from it. Only R_I
  // leaving more than kDeferredResidualLimit of the pixels still waits for a full render.
  StatusOr<SessionFrame> frame_with_background(const Job& job, const Camera& camera,
                                               std::vector<Outgoing>* out, double* charge) {
    const ServeOptions& o = server_.opts;
    motion_.add(job.view);
    if (background_ && background_->done.load(std::memory_order_acquire)) {
      std::shared_ptr<BackgroundReferences::Task> task = std::move(background_);
      log_background(task->reference ? "adopted" : "gave up", *task);
      if (task->reference) {
        // The view is where the reference was rendered: the reference is this frame, shown.
        // Else it is a hidden frame (bitstream.md 3.4) that the P-frame below names.
        const bool here = task->camera == camera;
        StatusOr<std::optional<SessionFrame>> adopted =
            stream_->adopt_reference(std::move(*task->reference), !here);
        if (!adopted.ok()) return adopted.status();
        if (adopted->has_value()) {
          SessionFrame& ref = **adopted;
          if (here) {
            // encode_job charges the frame as a full render; its bands were charged already.
            *charge -= reference_charge(o.width, o.height);
            return std::move(ref);
          }
          // Older than the request it comes with, so it keeps the id of the frame before it.
          push_frame(ref, last_frame_id_, task->view, task->camera.position, out);
        }
      }
    }
    bool due = false;
    // A reference in the background needs a spare core: while another session's job waits for
    // a worker, its bands would come out of this session's own share (fair_scheduler.h), and
    // the P-frames from the old reference meanwhile cost up to 0.65 of the render each
    // (render_charge.h), so a due reference is rendered for the frame itself, as with
    // --background-references off (session 10: eight clients, docs/results.md).
    const bool busy = server_.workers.others_waiting(lane_);
    StatusOr<SessionFrame> frame =
        busy ? stream_->encode(camera)
             : stream_->encode_deferring(camera, kDeferredResidualLimit, &due);
    if (!frame.ok()) return frame;
    if (frame->stats.type == FrameType::kIntra) {
      if (o.log)
        server_.log("session " + std::to_string(id_) + " background: foreground reference" +
                    (busy ? " (others wait), " : ", ") +
                    (background_ ? "one pending" : "none pending"));
      drop_background();  // the frame is a new reference already
      return frame;
    }
    if (o.references_ahead) plan_reference_ahead(frame->stats.frame);
    // The policy wants a reference now: one rendered ahead is no longer speculative.
    if (due && background_) background_->ahead = false;
    if (due && !background_) start_background(camera, job.view, frame->stats.frame, false);
    return frame;
  }

  // Without references in the background: the frame that needs a new reference waits for its
  // full render, which is rendered for a view ahead of a steady drag (references_ahead.h,
  // kForegroundDueFraction), and the frame is predicted from it. IBRAC: the reference goes to
  // the client first as a hidden I-frame (bitstream.md 3.4), as a background one does.
  StatusOr<SessionFrame> frame_in_foreground(const Job& job, const Camera& camera, bool new_stream,
                                             std::vector<Outgoing>* out) {
    const ServeOptions& o = server_.opts;
    motion_.add(job.view);
    const double max_angle = o.codec.max_angle;
    if (new_stream || !o.references_ahead || !(max_angle > 0)) return stream_->encode(camera);
    const std::vector<Camera> held = predicting_cameras();
    if (held.empty()) return stream_->encode(camera);
    const Vec3 center = stream_->bounds().center();
    const auto nearest = [&](const Camera& to) {
      double d = std::numeric_limits<double>::infinity();
      for (const Camera& c : held) d = std::min(d, view_change_degrees(c, to, center));
      return d;
    };
    const double away = nearest(camera);
    if (!(away > kForegroundDueFraction * max_angle)) return stream_->encode(camera);
    const std::optional<OrbitView> v = motion_.ahead(kForegroundReachFraction * max_angle);
    if (!v) return stream_->encode(camera);
    StatusOr<Camera> ahead = orbit_camera(*v, o.width, o.height);
    // Only a camera moving away from the references: one coming back is served by them.
    if (!ahead.ok() || !(nearest(*ahead) > away)) return stream_->encode(camera);
    // The reference the idle cores rendered (most of) for about this view, if any.
    std::optional<IdleReferences::Taken> idle = take_idle(*ahead, center, max_angle);
    const double ahead_degrees =
        view_change_degrees(idle ? idle->reference.camera : *ahead, camera, center);
    const OrbitView& ref_view = idle ? idle->view : *v;
    double waited = 1.0;  // the fraction of a full render this frame waits for
    if (transport_ == Transport::kIbrac) {
      if (!stream_renderer_) return stream_->encode(camera);
      Reference r = idle ? std::move(idle->reference)
                         : render_reference(*stream_renderer_, *ahead, stream_->walk_params(),
                                            last_shown_frame_);
      if (idle) waited = idle->foreground_fraction;
      const Vec3 eye = r.camera.position;
      StatusOr<std::optional<SessionFrame>> hidden = stream_->adopt_reference(std::move(r), true);
      if (!hidden.ok()) return hidden.status();
      if (hidden->has_value()) push_frame(**hidden, last_frame_id_, ref_view, eye, out);
    } else if (idle) {
      waited = idle->foreground_fraction;
      IBRAC_RETURN_IF_ERROR(
          stream_->place_reference_ahead(std::move(idle->reference), waited, idle->render_ms));
    } else {
      IBRAC_RETURN_IF_ERROR(stream_->place_reference_ahead(*ahead));
    }
    StatusOr<SessionFrame> frame = stream_->encode(camera);
    if (o.log && frame.ok()) {
      char line[200];
      std::snprintf(line, sizeof line, "session %llu frame %u reference ahead: %.1f degrees ahead",
                    static_cast<unsigned long long>(id_), frame->stats.frame, ahead_degrees);
      server_.log(line + (idle ? ", " + std::to_string(idle->foreground_rows) + " of " +
                                     std::to_string(o.height) + " rows rendered now" +
                                     ", the rest on the idle cores"
                               : std::string(", rendered now")));
    }
    // It waited for a full render, or the part of one the idle cores left: it says so (a video
    // frame's fraction says so already), and is charged for those rows as for a render
    // (render_charge.h).
    if (frame.ok() && transport_ == Transport::kIbrac)
      frame->rendered_fraction = std::min(1.0, frame->rendered_fraction + waited);
    if (frame.ok()) frame->reference_fraction = waited;
    return frame;
  }

  // --background-references idle (server/idle_references.h): the idle render, if one is in
  // flight for a camera within kIdleMatchFraction of --max-angle of `wanted`, finished now
  // (what the idle cores left of it) and taken; else none, and one in flight is dropped.
  std::optional<IdleReferences::Taken> take_idle(const Camera& wanted, const Vec3& center,
                                                 double max_angle) {
    if (!idle_) return std::nullopt;
    std::shared_ptr<IdleReferences::Task> task = std::move(idle_);
    if (!idle_serves(*task, wanted, center, max_angle)) {
      log_idle("dropped at the due frame", *task);
      IdleReferences::cancel(*task);
      return std::nullopt;
    }
    log_idle("taken", *task);
    return IdleReferences::take(*task, server_.arena, last_shown_frame_);
  }

  // The references a frame may be predicted from: the client's (IBRAC), the server's (video).
  std::vector<Camera> predicting_cameras() const {
    std::vector<Camera> held = stream_->held_cameras();
    if (const std::optional<Camera> c = stream_->reference_camera()) held.push_back(*c);
    return held;
  }

  // Whether the idle render `task` is of this stream and about `camera` (kIdleMatchFraction).
  bool idle_serves(const IdleReferences::Task& task, const Camera& camera, const Vec3& center,
                   double max_angle) const {
    return task.renderer == stream_renderer_ &&
           view_change_degrees(task.camera, camera, center) <= kIdleMatchFraction * max_angle;
  }

  // After each frame without references in the background: the reference ahead the foreground
  // rule will want next is rendered on the idle cores, where the motion goes
  // (idle_reference_view); a render in flight for a view the motion no longer goes to is
  // replaced.
  void plan_idle_reference() {
    const ServeOptions& o = server_.opts;
    const double max_angle = o.codec.max_angle;
    if (!idle_references() || !stream_ || !stream_renderer_ || !(max_angle > 0)) return;
    const std::vector<Camera> held = predicting_cameras();
    if (held.empty()) return;
    const Vec3 center = stream_->bounds().center();
    const std::optional<OrbitView> v =
        idle_reference_view(motion_, held, center, max_angle, o.width, o.height);
    if (!v) return;  // not moving, or the held references cover the way: keep what runs
    StatusOr<Camera> camera = orbit_camera(*v, o.width, o.height);
    if (!camera.ok()) return;
    if (idle_ && idle_serves(*idle_, *camera, center, max_angle)) return;
    drop_idle();
    idle_ = IdleReferences::new_task(stream_renderer_, *camera, *v, stream_->walk_params());
    idle_number_ = ++idle_tasks_;
    if (o.log) {
      const std::string name =
          "session " + std::to_string(id_) + " idle reference " + std::to_string(idle_number_);
      server_.log(name + ": submitted");
      idle_->on_done = [&server = server_, name] { server.log(name + ": all rows done"); };
    }
    server_.idle->submit(idle_);
  }

  void drop_idle() {
    if (!idle_) return;
    log_idle("dropped", *idle_);
    IdleReferences::cancel(*idle_);
    idle_.reset();
  }

  // Whether this session's references ahead are rendered on the idle cores: the ibrac
  // transport's only with `--background-references idle` (ServeOptions::idle_references_ibrac).
  bool idle_references() const {
    return server_.idle && (transport_ != Transport::kIbrac || server_.opts.idle_references_ibrac);
  }

  // serve --verbose: what became of an idle render, and how far it got.
  void log_idle(const char* what, const IdleReferences::Task& t) const {
    if (!server_.opts.log) return;
    using Ms = std::chrono::duration<double, std::milli>;
    char line[200];
    std::snprintf(line, sizeof line,
                  "session %llu idle reference %u: %s, %d of %d rows done, age %.0f ms",
                  static_cast<unsigned long long>(id_), idle_number_, what, t.rows_done(), t.rows(),
                  Ms(std::chrono::steady_clock::now() - t.submitted).count());
    server_.log(line);
  }

  // References ahead of the motion (server/references_ahead.h): after each P-frame of a drag,
  // start, replace or drop the render of the reference where the camera is going.
  void plan_reference_ahead(uint32_t frame_number) {
    const double max_angle = server_.opts.codec.max_angle;
    const std::vector<Camera> held = stream_->held_cameras();
    if (held.empty() || !(max_angle > 0)) return;
    // A render the policy asked for (not ahead) is left to finish: the camera needs it now.
    if (background_ && !background_->ahead) return;
    const auto camera_at = [&](double degrees) -> std::optional<std::pair<OrbitView, Camera>> {
      const std::optional<OrbitView> v = motion_.ahead(degrees);
      if (!v) return std::nullopt;
      StatusOr<Camera> c = orbit_camera(*v, server_.opts.width, server_.opts.height);
      if (!c.ok()) return std::nullopt;
      return std::make_pair(*v, *c);
    };
    const auto probe = camera_at(kAheadLeadFraction * max_angle);
    if (!probe) return;
    std::vector<const Camera*> held_ptrs;
    for (const Camera& c : held) held_ptrs.push_back(&c);
    const AheadAction action = ahead_action(held_ptrs, background_ ? &background_->camera : nullptr,
                                            &probe->second, stream_->bounds().center(), max_angle);
    if (action == AheadAction::kNothing) return;
    drop_background();
    if (action == AheadAction::kDrop) return;
    if (const auto target = camera_at(kAheadReachFraction * max_angle))
      start_background(target->second, target->first, frame_number, true);
  }

  void start_background(const Camera& camera, const OrbitView& view, uint32_t frame_number,
                        bool ahead) {
    if (!stream_renderer_) return;
    auto task = std::make_shared<BackgroundReferences::Task>();
    task->renderer = stream_renderer_;
    task->camera = camera;
    task->view = view;
    task->frame_number = frame_number;
    task->stream = stream_->walk_params();
    task->ahead = ahead;
    task->session = id_;
    background_ = task;
    if (server_.opts.log)
      server_.log("session " + std::to_string(id_) + " background: submit " +
                  (ahead ? "ahead" : "due") + " frame " + std::to_string(frame_number) +
                  ", in flight before it " + std::to_string(server_.backgrounds->in_flight()));
    server_.backgrounds->submit(background_lane_, std::move(task));
  }

  // serve --verbose: what became of a background render, and how long it queued and ran.
  void log_background(const char* what, const BackgroundReferences::Task& t) const {
    if (!server_.opts.log) return;
    using Ms = std::chrono::duration<double, std::milli>;
    const auto now = std::chrono::steady_clock::now();
    const bool ran = t.started != std::chrono::steady_clock::time_point{};
    const bool ended = t.finished != std::chrono::steady_clock::time_point{};
    char line[200];
    std::snprintf(
        line, sizeof line,
        "session %llu background: %s %s frame %u queued %.0f ms render %.0f ms age %.0f ms",
        static_cast<unsigned long long>(id_), what, t.ahead ? "ahead" : "due", t.frame_number,
        Ms((ran ? t.started : now) - t.submitted).count(),
        ran ? Ms((ended ? t.finished : now) - t.started).count() : 0.0,
        Ms(now - t.submitted).count());
    server_.log(line);
  }

  // At rest. IBRAC: a background reference rendered for this very view is the rest frame;
  // any other is dropped, since the rest frame becomes the reference. (A video stream's rest
  // frame leaves its reference alone, and a background one still comes with the next frame.)
  StatusOr<SessionFrame> rest_frame(const Camera& camera) {
    if (transport_ == Transport::kIbrac && background_) {
      std::shared_ptr<BackgroundReferences::Task> task = std::move(background_);
      // (With --near a reference is near-lossless, and a rest frame must be exact.)
      if (task->done.load(std::memory_order_acquire) && task->reference && task->camera == camera &&
          server_.opts.codec.near == 0) {
        StatusOr<std::optional<SessionFrame>> adopted =
            stream_->adopt_reference(std::move(*task->reference), false);
        if (!adopted.ok()) return adopted.status();
        if (adopted->has_value()) return std::move(**adopted);
      }
      task->cancel = true;
    }
    return stream_->encode_rest(camera, &cancel_rest_);
  }

  void drop_background() {
    if (!background_) return;
    log_background("dropped", *background_);
    background_->cancel = true;
    background_.reset();
  }

  FirstFrameCache<Outgoing>& first_frame_cache() {
    return server_.first_frames[binary_frame_header_ ? 1 : 0];
  }

  // The first job of a session that has sent nothing yet: the first scene, as the server
  // starts it, from its default view (what FirstFrameCache may serve).
  bool is_default_start(const Job& job) const {
    const ServeOptions& o = server_.opts;
    return job.restart && !job.id && job.scene == 0 && job.tolerance == o.codec.tolerance &&
           job.crf == o.video.crf && !job.tf && !job.clip && !job.key && !job.rest &&
           same_view(job.view, server_.default_views[0]);
  }

  // A job's messages that go before the job has ended (a frame whose hash follows).
  void on_job_output(std::vector<Outgoing> out) {
    if (open_) push_job_messages(std::move(out));
  }

  void push_job_messages(std::vector<Outgoing> out) {
    for (Outgoing& m : out) {
      if (m.ends_frame) {
        ++frames_unsent_;
        started_ = true;
      }
      push(std::move(m));
    }
  }

  void on_job_done(std::vector<Outgoing> out) {
    encoding_ = false;
    rest_running_ = false;
    last_exact_ = exact_sent_;  // exact_sent_ is the worker's; the job has ended
    if (!open_) return;
    push_job_messages(std::move(out));
    maybe_encode();
  }

  void push(Outgoing m) {
    if (!open_ || (closing_ && m.kind != Outgoing::kClose)) return;
    outq_.push_back(std::move(m));
    write_next();
  }

  void write_next() {
    if (writing_ || outq_.empty()) return;
    writing_ = true;
    Outgoing& m = outq_.front();
    auto self = shared_from_this();
    if (m.kind == Outgoing::kClose) {
      ws_.async_close(m.reason, [self](beast::error_code) {
        self->writing_ = false;
        self->open_ = false;
        self->outq_.clear();
      });
      return;
    }
    ws_.text(m.kind == Outgoing::kText);
    ws_.async_write(asio::buffer(m.data),
                    [self](beast::error_code ec, size_t) { self->on_write(ec); });
  }

  void on_write(beast::error_code ec) {
    writing_ = false;
    if (ec) {
      // The connection is gone; make sure the read loop ends too.
      open_ = false;
      outq_.clear();
      beast::error_code ignored;
      beast::get_lowest_layer(ws_).socket().close(ignored);
      return;
    }
    const bool frame_sent = outq_.front().ends_frame;
    if (frame_sent) --frames_unsent_;
    const bool slice_sent = outq_.front().ends_slice;
    outq_.pop_front();
    if (slice_sent) {
      slice_unsent_ = false;
      maybe_slice();
    }
    if (frame_sent && !desired_.dirty && !encoding_ && frames_unsent_ == 0) arm_rest_timer();
    write_next();
    maybe_encode();
  }

  Server& server_;
  websocket::stream<beast::tcp_stream> ws_;
  Executor strand_;
  asio::steady_timer rest_timer_;
  asio::steady_timer idle_timer_;
  const uint64_t id_;
  const std::string peer_;
  const Transport transport_;
  bool binary_frame_header_ = false;  // section 3.5, asked for in the request; set before accept
  bool hash_after_ = false;           // section 3.7, likewise
  const std::shared_ptr<FairScheduler::Lane> lane_;        // this session's place in the scheduler
  const std::shared_ptr<FairScheduler::Lane> slice_lane_;  // its slice requests' (4.5)
  // Its references rendered in the background, on its account (fair_scheduler.h).
  const std::shared_ptr<FairScheduler::Lane> background_lane_;
  // Strand state.
  Desired desired_;
  bool open_ = false;     // handshake done, not closed
  bool closing_ = false;  // a close frame of ours is queued (a limit was hit)
  double budget_ = 0;     // messages the client may still send now (take_message_budget)
  std::chrono::steady_clock::time_point budget_time_;
  bool encoding_ = false;
  bool started_ = false;  // a frame has been sent or queued: the session is past its start
  bool writing_ = false;
  std::deque<Outgoing> outq_;
  int frames_unsent_ = 0;
  // Slice requests (on_slice_request): one slot per orientation, one slice copied at a time.
  struct SliceJob {
    std::optional<int64_t> id;
    int scene = 0;
    int position = 0;
  };
  std::optional<SliceJob> pending_slices_[3];
  bool slicing_ = false;                  // a worker copies a slice
  bool slice_unsent_ = false;             // a slice's binary half is queued, not yet written
  bool rest_running_ = false;             // the running job is a rest frame (strand only)
  std::atomic<bool> cancel_rest_{false};  // set on the strand, read by the worker's render
  bool rest_due_ = false;                 // the view has not changed for --rest-ms
  bool last_exact_ = false;               // the newest frame sent is a lossless full render
  // Worker state: touched only by the session's one job in flight.
  std::unique_ptr<SessionStream> stream_;
  int stream_scene_ = -1;
  double stream_tolerance_ = 0;
  std::shared_ptr<const TransferFunction> stream_tf_;
  std::optional<ClipSettings> stream_clip_;
  std::shared_ptr<const ModelRenderer> stream_renderer_;  // what stream_ renders
  bool exact_sent_ = false;
  std::optional<int64_t> last_frame_id_;  // the id of the newest frame sent
  uint32_t last_shown_frame_ = 0;         // the number of the newest displayed frame sent
  // The reference being rendered in the background for this stream, if any.
  std::shared_ptr<BackgroundReferences::Task> background_;
  // The reference ahead being rendered on the idle cores for this stream, if any.
  std::shared_ptr<IdleReferences::Task> idle_;
  uint32_t idle_tasks_ = 0, idle_number_ = 0;  // idle renders submitted; idle_'s number (the log)
  MotionHistory motion_;  // the views of the recent frames, for references ahead
};

http::response<http::string_body> plain_response(http::status status, unsigned version,
                                                 bool keep_alive, const std::string& body) {
  http::response<http::string_body> res{status, version};
  res.set(http::field::server, "ibrac");
  res.set(http::field::content_type, "text/plain; charset=utf-8");
  res.keep_alive(keep_alive);
  res.body() = body + "\n";
  res.prepare_payload();
  return res;
}

// 401 without a token, 403 with a wrong one (docs/security.md); nullopt when allowed.
std::optional<http::response<http::string_body>> refuse_access(
    const Server& s, const http::request<http::string_body>& req) {
  const Access access = check_access(s.opts.token, req.target());
  if (access == Access::kAllowed) return std::nullopt;
  const bool missing = access == Access::kNoToken;
  return plain_response(missing ? http::status::unauthorized : http::status::forbidden,
                        req.version(), false,
                        missing ? "access token required: open the address ibrac serve printed"
                                : "wrong access token");
}

http::response<http::string_body> file_response(const Server& s,
                                                const http::request<http::string_body>& req) {
  const unsigned v = req.version();
  const bool keep = req.keep_alive();
  if (req.method() != http::verb::get && req.method() != http::verb::head) {
    auto res = plain_response(http::status::method_not_allowed, v, keep, "only GET and HEAD");
    res.set(http::field::allow, "GET, HEAD");
    return res;
  }
  StatusOr<std::string> name = request_path_to_name(req.target());
  if (!name.ok()) return plain_response(http::status::not_found, v, keep, "not found");
  // The page and its own files are public (they hold no data); anything else a --web-root
  // folder has needs the token.
  if (!is_page_file(*name)) {
    if (auto refused = refuse_access(s, req)) return std::move(*refused);
  }
  StatusOr<std::string> body = load_client_file(s.opts.web_root, *name);
  if (!body.ok()) return plain_response(http::status::not_found, v, keep, "not found");
  http::response<http::string_body> res{http::status::ok, v};
  res.set(http::field::server, "ibrac");
  res.set(http::field::content_type, content_type_for(*name));
  res.set(http::field::cache_control, "no-cache");
  res.set("X-Content-Type-Options", "nosniff");
  res.set("Content-Security-Policy",
          "default-src 'self'; script-src 'self' 'wasm-unsafe-eval'; style-src 'self'; "
          "img-src 'self' data: blob:; connect-src 'self'; frame-ancestors 'none'");
  // Cross-origin isolation (section 2): the page gets SharedArrayBuffer and WebAssembly
  // threads, and fine timers for its own measurements; it loads nothing from elsewhere.
  res.set("Cross-Origin-Opener-Policy", "same-origin");
  res.set("Cross-Origin-Embedder-Policy", "require-corp");
  res.set("Cross-Origin-Resource-Policy", "same-origin");
  res.keep_alive(keep);
  const size_t size = body->size();
  if (req.method() == http::verb::get) res.body() = std::move(body.value());
  res.content_length(size);
  return res;
}

std::string peer_name(const tcp::socket& socket) {
  beast::error_code ec;
  const tcp::endpoint ep = socket.remote_endpoint(ec);
  if (ec) return "?";
  return ep.address().to_string() + ":" + std::to_string(ep.port());
}

asio::awaitable<void> http_session(Server& s, beast::tcp_stream stream) {
  beast::flat_buffer buffer;
  beast::error_code ec;
  for (;;) {
    http::request_parser<http::string_body> parser;
    parser.header_limit(16 * 1024);
    parser.body_limit(4 * 1024);
    stream.expires_after(kHttpTimeout);
    co_await http::async_read(stream, buffer, parser,
                              asio::redirect_error(asio::use_awaitable, ec));
    if (ec == http::error::end_of_stream || ec == beast::error::timeout ||
        ec == asio::error::operation_aborted)
      break;
    if (ec) {
      // Unparsable request: say so once and hang up.
      auto res = plain_response(http::status::bad_request, 11, false, "bad request");
      co_await http::async_write(stream, res, asio::redirect_error(asio::use_awaitable, ec));
      break;
    }
    http::request<http::string_body> req = parser.release();
    if (websocket::is_upgrade(req)) {
      const unsigned v = req.version();
      StatusOr<std::string> name = request_path_to_name(req.target());
      const std::string origin(req[http::field::origin]);
      std::optional<http::response<http::string_body>> refuse;
      if (!name.ok() || *name != "ws") {
        refuse = plain_response(http::status::not_found, v, false, "the WebSocket is at /ws");
      } else if (auto refused = refuse_access(s, req)) {
        // Before anything else: no hello (scene list), no frame without the token.
        refuse = std::move(refused);
      } else if (!origin.empty() && origin != "http://" + std::string(req[http::field::host]) &&
                 origin != "https://" + std::string(req[http::field::host])) {
        // (https: the page came through a TLS reverse proxy, docs/security.md section 3.)
        // A page from another site must not drive this server through the user's browser.
        refuse =
            plain_response(http::status::forbidden, v, false, "cross-origin WebSocket refused");
      } else if (s.sessions.load() >= s.opts.max_sessions) {
        refuse = plain_response(http::status::service_unavailable, v, false,
                                "too many sessions; try again later");
      }
      if (refuse) {
        co_await http::async_write(stream, *refuse, asio::redirect_error(asio::use_awaitable, ec));
        break;
      }
      stream.expires_never();
      std::string peer = peer_name(stream.socket());
      // Section 2.1: the client names what it decodes in its request; the server picks.
      const Transport transport = choose_transport(s.transports, client_decoders(req.target()));
      auto session = std::make_shared<WsSession>(s, std::move(stream), std::move(peer), transport);
      asio::co_spawn(session->strand(), WsSession::run(session, std::move(req)),
                     log_exception(s, "session"));
      co_return;
    }
    auto res = file_response(s, req);
    const bool keep = res.keep_alive();
    co_await http::async_write(stream, res, asio::redirect_error(asio::use_awaitable, ec));
    if (ec || !keep) break;
  }
  stream.socket().shutdown(tcp::socket::shutdown_send, ec);
}

asio::awaitable<void> accept_loop(Server& s) {
  for (;;) {
    tcp::socket socket(asio::make_strand(s.ioc));
    beast::error_code ec;
    co_await s.acceptor.async_accept(socket, asio::redirect_error(asio::use_awaitable, ec));
    if (!s.acceptor.is_open()) co_return;
    if (ec) {
      // Out of file descriptors and the like: back off instead of spinning.
      asio::steady_timer pause(s.ioc, 50ms);
      co_await pause.async_wait(asio::redirect_error(asio::use_awaitable, ec));
      continue;
    }
    socket.set_option(tcp::no_delay(true), ec);
    asio::co_spawn(socket.get_executor(), http_session(s, beast::tcp_stream(std::move(socket))),
                   log_exception(s, "http"));
  }
}

}  // namespace

Status check_serve_options(const ServeOptions& options) {
  if (options.width < 1 || options.height < 1) return invalid_argument("serve: bad image size");
  if (options.port < 0 || options.port > 65535)
    return invalid_argument("--port: must be 0..65535, got " + std::to_string(options.port));
  if (options.max_sessions < 1) return invalid_argument("--max-sessions: must be at least 1");
  if (options.max_message_rate < 1)
    return invalid_argument("--max-message-rate: must be at least 1");
  if (options.idle_timeout_s < 0) return invalid_argument("--idle-timeout: must be 0 or more");
  beast::error_code ec;
  asio::ip::make_address(options.bind, ec);
  if (ec) return invalid_argument("--bind: '" + options.bind + "' is not an IP address");
  std::error_code fs_ec;
  if (!options.web_root.empty() && !std::filesystem::is_directory(options.web_root, fs_ec))
    return invalid_argument("--web-root: '" + options.web_root + "' is not a directory");
  return Status::Ok();
}

Status serve(const ServeOptions& options) {
  if (options.scenes.empty()) return invalid_argument("serve: no scene to serve");
  IBRAC_RETURN_IF_ERROR(check_serve_options(options));
  beast::error_code ec;
  const asio::ip::address address = asio::ip::make_address(options.bind, ec);

  Server s(options);
  for (Transport t : options.transports)
    if (transport_available(t)) s.transports.push_back(t);
  IBRAC_RETURN_IF_ERROR(check_session_memory(s.transports, options.width, options.height,
                                             options.max_session_memory_mib,
                                             options.codec.max_references));
  for (const ServedScene& sc : options.scenes) {
    s.scene_infos.push_back({sc.name, sc.renderer->describe()});
    s.default_views.push_back(
        default_view(sc.renderer->framing_bounds(), options.width, options.height));
    const auto* volume = dynamic_cast<const VolumeRenderer*>(sc.renderer.get());
    s.volumes.push_back(volume);
    s.histograms.push_back(volume ? volume->histogram() : std::vector<double>{});
  }
  const tcp::endpoint endpoint(address, static_cast<unsigned short>(options.port));
  const std::string where = "--bind " + options.bind + " --port " + std::to_string(options.port);
  s.acceptor.open(endpoint.protocol(), ec);
  if (!ec) s.acceptor.set_option(asio::socket_base::reuse_address(true), ec);
  if (!ec) s.acceptor.bind(endpoint, ec);
  if (!ec) s.acceptor.listen(asio::socket_base::max_listen_connections, ec);
  if (ec) return io_error(where + ": cannot listen: " + ec.message());
  const unsigned short port = s.acceptor.local_endpoint(ec).port();

  asio::signal_set signals(s.ioc, SIGINT, SIGTERM);
  asio::steady_timer grace(s.ioc);
  signals.async_wait([&](const beast::error_code& e, int) {
    if (e) return;
    s.log("stopping");
    s.acceptor.close();
    std::vector<std::shared_ptr<WsSession>> live;
    {
      std::lock_guard lock(s.live_mu);
      for (auto& w : s.live)
        if (auto p = w.lock()) live.push_back(std::move(p));
    }
    for (auto& p : live) asio::post(p->strand(), [p] { p->shutdown(); });
    grace.expires_after(kShutdownGrace);
    grace.async_wait([&](const beast::error_code&) { s.ioc.stop(); });
  });
  asio::co_spawn(s.ioc, accept_loop(s), log_exception(s, "listener"));

  if (options.on_listening) {
    const std::string host =
        address.is_v6() ? "[" + address.to_string() + "]" : address.to_string();
    options.on_listening("http://" + host + ":" + std::to_string(port) + "/");
  }
  s.ioc.run();
  // Encodes in flight finish (their results go nowhere), queued ones are dropped; then
  // everything is torn down.
  s.workers.shutdown();
  return Status::Ok();
}

}  // namespace ibrac::server
