// Decoder: turns sequence headers and frame records into derived frames, with no 3D data. The
// same class runs natively (`ibrac decode`) and as WebAssembly in the browser.
//
// Every input byte is untrusted: errors are Statuses naming the frame and byte offset. After a
// damaged frame the decoder refuses P-frames whose reference it does not hold, and recovers at
// the next I-frame (docs/bitstream.md section 8).
//
// The codes each call returns are listed beside it (base/status.h): kCorrupt and kUnsupported
// and kLimit describe the input, kInvalidArgument a call the caller should not have made. No
// call returns kNotFound, kIo or kCancelled.
#pragma once

#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "base/image.h"
#include "base/status.h"
#include "decoder/bitstream.h"
#include "decoder/epipolar_walk.h"
#include "decoder/multi_reference.h"
#include "decoder/predicted_frame.h"
#include "decoder/reference.h"
#include "decoder/reference_choice.h"

namespace ibrac {

struct DecodedFrame {
  uint32_t frame_number = 0;
  FrameType type = FrameType::kIntra;
  Camera camera;
  ColorImage color;
  uint32_t residual_pixels = 0;  // P-frames: possible hits read from the stream
  size_t record_bytes = 0;
  // Version 2 (docs/bitstream.md 3.4): decoded and stored, not displayed. Callers that show or
  // hash frames skip it; `color` still holds the decoded frame.
  bool hidden = false;
  int stored_slot = -1;  // the reference slot the frame was stored in; -1: not stored
  // P-frames: how many of the references it names had their walk run ahead by
  // Decoder::predict (the rest were walked by decode_frame). The frame is the same either way.
  int predicted_walks = 0;
};

struct DecoderOptions {
  int threads = 0;  // R_I threads; 0: all cores
  // Section 7: a decoder may refuse streams larger than it wants to hold. About 40 bytes per
  // pixel are held while a P-frame decodes, so the default (4096 x 4096) bounds that at 640 MiB.
  uint64_t max_pixels = kDefaultMaxDecodePixels;
  // If set, R_I's rows run as its tasks and `threads` is ignored: a pool that lives as long as
  // the decoder (decoder/row_pool.h; WebAssembly, where a thread started per pass costs a
  // Worker round trip) or the server's arena. Any split gives the same bits.
  TaskRunner runner{};
};

// The preview of Decoder::preview() from a given reference: R_I for `camera`, then
// fill_preview_holes. The web client's video transports keep their preview reference outside
// any Decoder (docs/video-stream.md 4.2).
// Returns kOk, or kInvalidArgument if `camera`'s size is not the reference's.
// The preview's holes: possible hits without an estimate, and depth-jump crossings (whose
// estimate is the nearer surface's edge, which would stretch every silhouette into a streak).
// Each run of holes in a row takes the colour of the farther of the two pixels that bound it
// (a miss counts as infinitely far: the region a new view uncovers mostly shows what lies
// behind), or of the one that exists; a row of holes only takes the row above. Not normative:
// only the page's preview uses it, never a decoded frame.
void fill_preview_holes(Extraction* ex);

Status preview_from_reference(const Reference& ref, const WalkParams& params, const Camera& camera,
                              const RowRunner& rows, ColorImage* out);

class Decoder {
 public:
  explicit Decoder(DecoderOptions options = {}) : options_(options) {}

  // Section 2. Resets all references. Returns
  //   kOk;
  //   kCorrupt: too short, wrong magic, wrong header_size or checksum, a field out of range;
  //   kUnsupported: a bitstream version this decoder does not read;
  //   kLimit: a size beyond 8192 or more pixels than DecoderOptions::max_pixels, or more
  //     than 8 reference slots.
  // On an error the decoder keeps the header and references it had.
  Status set_sequence_header(std::span<const uint8_t> bytes);
  bool has_header() const { return header_.has_value(); }
  const SequenceHeader& header() const { return *header_; }

  // Section 3: one whole frame record; `offset` is its position in the stream (for messages).
  // Returns
  //   kOk: *out holds the frame;
  //   kInvalidArgument: no sequence header has been set;
  //   kCorrupt: the record breaks section 3 (size, checksum, a field), its payload is damaged
  //     or truncated, or it names a reference the decoder does not hold (a lost frame; the
  //     first such reference of its list is named);
  //   kUnsupported: a P-frame with several references in a version-1 stream.
  // On an error *out is unspecified and no reference changes, so decoding resumes with the next
  // frame whose reference is intact.
  Status decode_frame(std::span<const uint8_t> record, uint64_t offset, DecodedFrame* out);

  // An immediate estimate for a camera no frame has arrived for yet (the web client shows it
  // while the user drags): R_I against the nearest held reference (quick_preview.h
  // view_change; the newest of equals), possible hits filled from R_I's
  // estimate or their nearest extracted neighbour. Not part of the bitstream; the derived frame
  // that arrives later replaces it. `camera` must have the stream's width and height.
  // Returns kOk, or kInvalidArgument before the sequence header or the first reference, or for
  // a camera of another size.
  Status preview(const Camera& camera, ColorImage* out) const;

  // R_I ahead of the record (issue 10): walks `camera` now against the references the server
  // will most likely name for it (docs/protocol.md 5.3, decoder/reference_choice.h: the held one
  // nearest by view_change_degrees, ties to the lower slot, and the next nearest too when it
  // lies within `max_angle`, at most two; max_angle <= 0: no limit), and keeps each walk keyed
  // by the camera's bits, the slot, and which reference the slot held. decode_frame uses a kept
  // walk only for a P-frame whose camera is bit for bit `camera` and that names that slot while
  // it still holds that reference; any other frame walks as before, so what is decoded never
  // depends on predictions (tested). Walks already kept are not run again; the walks asked for
  // least recently give way to new ones (at most kMaxKeptWalks). Not part of the bitstream.
  // Returns kOk (also when no reference is held: nothing to walk), or kInvalidArgument before
  // the sequence header, for a camera of another size, or one no record could carry (section
  // 3.3: finite, positive focal, orthonormal basis, within 10^12 of the origin).
  //
  // The second of the two is walked only while the server names it: serve lists a second
  // reference only when it pays (encoder/second_reference.h), on a minority of the P-frames
  // offered two, and a walk the record does not use is a whole walk wasted (on a machine shared
  // with the server, taken from the server's frame). So after a P-frame that could have named
  // two of the held references (the same rule, with the last predict()'s max_angle) and named
  // one, predict() walks only the nearest until a P-frame names two again or a new reference
  // is stored (the pair changes; the first frames near a new reference are the ones that most
  // often name both). A second walk not run ahead is run by decode_frame when its record names
  // it: the frame is the same either way.
  Status predict(const Camera& camera, double max_angle);
  static constexpr size_t kMaxKeptWalks = 4;
  size_t kept_walks() const;
  // Walks predict() has run since the decoder was made (for the page's figures: against the
  // walks the frames used, DecodedFrame::predicted_walks, it gives the walks run in vain).
  uint64_t walks_run_ahead() const { return walks_run_ahead_; }
  // Whether predict() now walks the second reference it could (see above).
  bool walks_second_ahead() const { return walk_second_ahead_; }

  // The reference held in `slot`, or null when the slot is empty or beyond the header's count.
  const Reference* reference(int slot) const {
    if (slot < 0 || static_cast<size_t>(slot) >= slots_.size() || !slots_[slot]) return nullptr;
    return &*slots_[static_cast<size_t>(slot)];
  }

 private:
  // The held references the server's rule offers for `camera` (protocol.md 5.3,
  // choose_references): what predict() walks, and what decode_frame compares a record with.
  ReferenceChoice served_references(const Camera& camera, double max_angle) const;
  // Makes spare_ the reference of `slot`; the reference it held becomes spare_.
  void store_spare(int slot);
  RowRunner rows() const {
    return options_.runner ? RowRunner(options_.runner) : RowRunner(options_.threads);
  }

  // A walk run by predict(): extract_one of the reference `generation` in `slot` for `camera`.
  struct KeptWalk {
    bool valid = false;
    Camera camera;
    int slot = -1;
    uint64_t generation = 0;
    uint64_t made = 0;  // predict()'s count when last asked for: the oldest gives way first
    Extraction walk;
  };
  // The kept walk for `camera` against the reference now in `slot`, or null.
  KeptWalk* kept_walk(const Camera& camera, int slot);

  DecoderOptions options_;
  std::optional<SequenceHeader> header_;
  std::vector<std::optional<Reference>> slots_;
  // Which reference each slot holds: a number no other reference of this decoder had (frame
  // numbers do not say it: a hidden reference has a displayed frame's number, 5.2 of
  // protocol.md).
  std::vector<uint64_t> slot_generation_;
  uint64_t generations_ = 0;
  uint64_t predictions_ = 0;
  uint64_t walks_run_ahead_ = 0;
  // predict()'s second walk (see predict): the last max_angle it was given (< 0: never
  // called, nothing learned), and whether the server named both the last time it could.
  double predict_max_angle_ = -1;
  bool walk_second_ahead_ = true;
  std::vector<KeptWalk> kept_;
  std::vector<Extraction> more_walks_;  // decode_frame's walks of a frame's further references
  int newest_slot_ = -1;
  // Storage kept from frame to frame (no effect on what is decoded): the P-frame being decoded,
  // and a reference's worth of buffers that the next stored frame is decoded or derived into.
  PredictedFrame scratch_;
  Reference spare_;
};

}  // namespace ibrac
