// Encoder: the server side of IBRAC (paper section 2.3). For each camera it runs R_I against the
// current reference, renders only the possible-hit pixels with R_M, and codes them; or, when the
// reference policy says so, renders and codes a whole I-frame. Its derived frames are bit for
// bit those the decoder makes from the stream (the decoder's own code computes them here).
#pragma once

#include <array>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <span>
#include <vector>

#include "base/status.h"
#include "base/task_runner.h"
#include "base/view_change.h"
#include "decoder/bitstream.h"
#include "decoder/epipolar_walk.h"
#include "decoder/reference.h"
#include "encoder/second_reference.h"
#include "render/model_renderer.h"

namespace ibrac {

struct PredictedFrame;  // decoder/predicted_frame.h

// The default smoothness threshold: a relative jump in inverse depth between two neighbouring
// samples of the walk (docs/bitstream.md 6.5). Scale-free, so one value serves every scene;
// chosen from the tolerance sweep in docs/results.md.
inline constexpr double kDefaultTolerance = 0.05;
// 12 bits of inverse depth resolve 1/4000 of the scene's depth range: far finer than the
// tolerance needs, and 16 bits spend 4 more bits per pixel of every I-frame on noise.
inline constexpr int kDefaultDepthBits = 12;
// The largest --max-magnification a header can carry (255/64, bitstream.md 2).
inline constexpr double kMaxMagnification = 255.0 / 64.0;

struct EncoderConfig {
  double tolerance = kDefaultTolerance;
  double max_residual = 0.15;       // a new I-frame when R_I leaves more than this fraction
  double max_angle = 6.0;           // or when the view has turned more than this, degrees (0: off)
  int iframe_interval = 0;          // or every K frames; 0: never by count
  bool derived_references = false;  // each P-frame's derived image becomes the reference
  int threads = 0;                  // R_I's plain threads if no ri_runner; 0: all cores
  // Runs R_I's rows (decoder/parallel_rows.h); empty: `threads` std::threads. The server and
  // the CLI pass their shared TBB arena's (render/shared_arena.h), on which R_M runs too.
  TaskRunner ri_runner;
  int depth_bits = kDefaultDepthBits;  // reference depth precision (bitstream.md 4.1)
  // Near-lossless colors (bitstream.md 5.5): every channel of I-frame and residual pixels
  // within +-near of R_M's, 0..kMaxNear; 0 is lossless. Rest frames (encode_rest) are exact.
  int near = 0;
  // Sharp zooms (bitstream.md 6.9): a definite hit whose reference is magnified more than this
  // (one reference pixel over that many frame pixels across) is rendered instead; 0: off, else
  // 1 .. kMaxMagnification, carried in 1/64ths.
  double max_magnification = 0;
  // The header's reference slots (bitstream.md 2): 2 for encode_placed_reference() and
  // encode_predicted_from() with two references (references_ahead.h, two_reference_order).
  int max_references = 1;
  // Whether a P-frame offered two references (encode_predicted_from/_within) lists the second:
  // second_reference.h. The stream is valid either way.
  SecondReference second_reference = SecondReference::kAlways;
  // false: the records are not written (EncodedFrame::record stays empty, stats.bytes 0) and
  // nothing is entropy-coded; the derived frames, the references and the depth are those of
  // coding, bit for bit (uncoded_frame.h). For the video transports, which send the frames IBRAC
  // builds through a video codec and never the records; needs near 0.
  bool code_records = true;
};

struct FrameStats {
  uint32_t frame = 0;
  FrameType type = FrameType::kIntra;
  bool hidden = false;  // a reference coded ahead, never displayed (bitstream.md 3.4)
  size_t bytes = 0;
  double bpp = 0;
  double residual_fraction = 0;  // the paper's b; 1 for I-frames
  bool exact = false;            // an I-frame whose colors are R_M's exactly (near 0 or `exact`)
  uint32_t residual_pixels = 0;
  double encode_ms = 0, ri_ms = 0, rm_ms = 0, entropy_ms = 0;
  // Possible hits by reason (epipolar_walk.h), indexed by PossibleReason; P-frames only.
  std::array<uint32_t, kPossibleReasonCount> reasons{};
  uint32_t reason_count(PossibleReason r) const { return reasons[static_cast<size_t>(r)]; }
  // P-frames offered several references (encode_predicted_from/_within): how many it lists,
  // how many were offered, the view change from each offered one and the walk of each listed
  // one (ms; the rest of ri_ms is the combination), and the possible hits the first walk left.
  uint8_t references = 0, offered_references = 0;
  std::array<double, 2> reference_degrees{};
  std::array<double, 2> reference_walk_ms{};
  uint32_t first_possible_hits = 0;
};

struct EncodedFrame {
  std::vector<uint8_t>
      record;  // one frame record (bitstream.md section 3); none without code_records
  FrameStats stats;
  ColorImage derived;  // the frame as every decoder will show it
  // The frame's own depth codes (4.1, for its camera), after Encoder::request_frame_depth():
  // R_I's estimates where it proved a hit, R_M's depth where it ray-cast, 0 for misses. Empty
  // otherwise. The video transports send them as a preview depth (video_stream_encoder.h).
  std::vector<uint16_t> depth_code;
};

// The bounds a stream carries for a renderer: its own, grown by kBoundsPadding of the diagonal,
// so that a ray crossing a surface on the box's faces (a ground plane) runs on well behind it
// before it leaves the bounds, and the walk sees it pass behind.
inline constexpr double kBoundsPadding = 0.02;
Aabb stream_bounds(const Aabb& renderer_bounds);

// Renders a full reference image with R_M, depth quantized as an I-frame carries it
// (bitstream.md 4.1): exactly the reference the decoder will hold.
Reference render_reference(const ModelRenderer& renderer, const Camera& camera,
                           const WalkParams& stream, uint32_t frame_number);
// The same, stopped early once `cancel` becomes true (then nothing): for the optional full
// renders of a server (rest frames), which a newer camera must not wait for.
std::optional<Reference> render_reference(const ModelRenderer& renderer, const Camera& camera,
                                          const WalkParams& stream, uint32_t frame_number,
                                          const std::atomic<bool>* cancel);

// The reference made of a full render of `camera` (render_frame's images, however rendered):
// what render_reference gives. For a server that renders references in bands of rows.
Reference reference_from_render(const Camera& camera, ColorImage color, const DepthImage& depth,
                                std::vector<uint8_t> view_dependent, const WalkParams& stream,
                                uint32_t frame_number);

// The checks of Encoder::create() that need no renderer: the size (1..8192 a side, at most the
// pixels decoders accept by default) and each field of the config in range. Errors name the
// option ("--tolerance must be in (0, 1]"), so the CLI checks them before it loads a scene.
Status check_encoder_config(int width, int height, const EncoderConfig& config);

class Encoder {
 public:
  static StatusOr<std::unique_ptr<Encoder>> create(std::shared_ptr<const ModelRenderer> renderer,
                                                   int width, int height, EncoderConfig config);

  const SequenceHeader& header() const { return header_; }
  std::vector<uint8_t> sequence_header() const { return write_sequence_header(header_); }

  // Encodes the next frame for `camera` (its width and height must be the stream's).
  StatusOr<EncodedFrame> encode(const Camera& camera, bool force_intra = false);
  // An I-frame for `camera` (a server's rest frame) that gives up with StatusCode::kCancelled,
  // leaving the encoder as it was, once `cancel` becomes true during its render. Its colors are
  // lossless (the `exact` flag, bitstream.md 5.5) whatever config.near: a view at rest is sent
  // without loss. It is stored in `slot` (a server that keeps several references).
  StatusOr<EncodedFrame> encode_rest(const Camera& camera, const std::atomic<bool>* cancel,
                                     uint8_t slot = 0);

  // The video transports only (video_stream_encoder.h, "references placed ahead"): renders
  // R_M's full frame for `camera` and makes it the reference the next P-frames are predicted
  // from, without coding it (a .ibrac stream could not name such a reference; a video stream
  // never carries references). `frame_number` names the frame that shows this camera.
  Status take_reference(const Camera& camera, uint32_t frame_number);
  // The next P-frame from slot 0 (encode()'s) also gives its depth codes in
  // EncodedFrame::depth_code: a video server that rendered its reference ahead of the camera
  // (take_reference for a view no frame shows) still owes its client a preview depth for a
  // frame it does show.
  void request_frame_depth() { frame_depth_requested_ = true; }

  // A server that renders new references off its critical path (docs/architecture.md,
  // "References in the background"): the next frame as a P-frame from the current reference
  // even when the reference policy asks for a new one, which it then says in
  // `*reference_due`; an I-frame as encode() makes it only when there is no reference, when
  // `force_intra`, or when R_I leaves more than `max_fraction` of the pixels to R_M.
  StatusOr<EncodedFrame> encode_deferring_reference(const Camera& camera, bool force_intra,
                                                    double max_fraction, bool* reference_due);
  // The I-frame of `reference`, which render_reference() made for this stream
  // (walk_params_of(header())) on another thread; it becomes slot `slot`. Displayed: the next
  // frame, under the next number, the record encode_intra() would have written for its camera.
  // `hidden` (bitstream.md 3.4, a server's reference rendered in the background): stored, never
  // displayed, named by reference.frame_number (the displayed frame whose camera it has); the
  // displayed frames' numbering goes on unchanged.
  StatusOr<EncodedFrame> encode_reference(Reference reference, uint8_t slot = 0,
                                          bool hidden = false);
  // The same reference made slot 0 with no record (the video transports, whose references only
  // the server sees); the next P-frames are predicted from it.
  Status adopt_reference(Reference reference);
  // Version 2, for a camera path known in advance (references_ahead.h, two_reference_order):
  // an I-frame for `camera` numbered `frame_number`, stored in `slot`; `hidden`: coded ahead of
  // the frames it serves and never displayed (bitstream.md 3.4).
  StatusOr<EncodedFrame> encode_placed_reference(const Camera& camera, uint32_t frame_number,
                                                 uint8_t slot, bool hidden);
  // A P-frame numbered `frame_number` predicted from the references in `slots`, in that order
  // (bitstream.md 6.7: the first hit wins), with no reference policy. Each slot must hold one.
  StatusOr<EncodedFrame> encode_predicted_from(const Camera& camera, uint32_t frame_number,
                                               std::span<const uint8_t> slots);
  // The same, unless R_I leaves more than `max_fraction` of the pixels to R_M: then nothing is
  // rendered or coded, the encoder is unchanged, and the result is empty (a server that keeps
  // several references then renders a new one, server/reference_slots.h).
  StatusOr<std::optional<EncodedFrame>> encode_predicted_within(const Camera& camera,
                                                                uint32_t frame_number,
                                                                std::span<const uint8_t> slots,
                                                                double max_fraction);
  // The number the next displayed frame gets, and what slot `s` holds (the decoder's too).
  uint32_t next_frame_number() const { return next_frame_; }
  const std::optional<Reference>& slot(size_t s) const { return slots_.at(s); }

  // For the raw-residual baselines of the benchmark: the possible-hit colors of the last
  // P-frame, RGB8 in scan order, which is what the paper compressed with gzip.
  const std::vector<uint8_t>& last_raw_residual() const { return last_raw_residual_; }

  // The reference the next P-frame is predicted from (slot 0), if there is one: the video
  // transports send its depth to clients for their preview (video_stream_encoder.h).
  const std::optional<Reference>& reference() const { return slots_[0]; }

 private:
  Encoder(std::shared_ptr<const ModelRenderer> renderer, SequenceHeader header,
          EncoderConfig config)
      : renderer_(std::move(renderer)), header_(header), config_(config) {}
  StatusOr<EncodedFrame> encode_intra(const Camera& camera,
                                      const std::atomic<bool>* cancel = nullptr,
                                      bool exact = false);
  StatusOr<EncodedFrame> encode_intra_as(const Camera& camera, uint32_t frame_number, uint8_t slot,
                                         bool hidden, const std::atomic<bool>* cancel, bool exact);
  // The I-frame record of a rendered reference, numbered `frame_number`, which becomes slot
  // `slot` (encode_intra_as's second half); `start` and `rm_ms` for its stats, `exact` as
  // encode_intra's, `hidden` as encode_placed_reference's. It leaves next_frame_ to its caller.
  EncodedFrame code_intra_frame(Reference ref, std::chrono::steady_clock::time_point start,
                                double rm_ms, bool exact, uint32_t frame_number, uint8_t slot,
                                bool hidden);
  // encode()'s path once no I-frame was forced: R_I, then the P-frame or, beyond
  // `max_fraction` of possible hits, an I-frame.
  StatusOr<EncodedFrame> encode_from_reference(const Camera& camera, double max_fraction);
  bool intra_due(const Camera& camera, bool force_intra) const;
  // The P-frame of `pf` (R_I's result for `camera` from the references in `slots`): R_M on its
  // possible hits, the residual coder, the record; `start` is when encode() began.
  // `frame_depth`: pf was prepared with depth, and R_M's depth of the possible hits is written
  // into pf.depth_code too (request_frame_depth()).
  StatusOr<EncodedFrame> encode_predicted(const Camera& camera, PredictedFrame& pf,
                                          std::chrono::steady_clock::time_point start,
                                          uint32_t frame_number, std::span<const uint8_t> slots,
                                          bool frame_depth = false);

  // R_I for `camera` into *pf from the offered `refs` (those of `slots`, nearest first), the
  // second listed only as config.second_reference says (second_reference.h); the listed
  // slots (a prefix of `slots`) and the walks' stats into *st.
  std::span<const uint8_t> walk_listed_references(const Camera& camera,
                                                  std::span<const Reference* const> refs,
                                                  std::span<const uint8_t> slots,
                                                  PredictedFrame* pf, FrameStats* st);

  std::shared_ptr<const ModelRenderer> renderer_;
  SequenceHeader header_;
  EncoderConfig config_;
  std::array<std::optional<Reference>, kMaxReferences> slots_;  // the decoder's, 4.3
  uint32_t next_frame_ = 0;
  uint32_t frames_since_intra_ = 0;
  bool frame_depth_requested_ = false;
  std::vector<uint8_t> last_raw_residual_;
  SecondReferenceCosts second_costs_;   // this stream's measured costs (second_reference.h)
  std::vector<Extraction> more_walks_;  // the walks of the further references, kept for storage
};

}  // namespace ibrac
