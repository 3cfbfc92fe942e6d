// The one writer of per-frame statistics: `ibrac encode --stats`, `ibrac decode --stats` and the
// server's frame messages take their keys, and how many decimals each value keeps, from here,
// so that the same quantity has the same key everywhere (docs/architecture.md, "Per-frame
// stats", lists them). The writers are templates over a sink, so that the CLI writes JSON lines
// (StatsLine below) and the server fills its own JSON object, with the same calls.
//
// A sink has add_uint(key, uint64_t), add_real(key, double, decimals), add_text(key, text),
// add_bool(key, bool) and add_null(key).
#pragma once

#include <cstdint>
#include <string>
#include <string_view>

#include "decoder/decoder.h"
#include "decoder/epipolar_walk.h"
#include "encoder/encoder.h"

namespace ibrac {

// Decimals kept: fractions and bits per pixel to 1e-6, times to 1 us, PSNR to 1e-4 dB.
inline constexpr int kFractionDecimals = 6;
inline constexpr int kMsDecimals = 3;
inline constexpr int kPsnrDecimals = 4;

// A flat JSON object built key by key, for the CLI's one-line-per-frame files. Keys and text
// values are the writers' own names (plain ASCII), so nothing is escaped.
class StatsLine {
 public:
  void add_uint(std::string_view key, uint64_t v);
  void add_real(std::string_view key, double v, int decimals);
  void add_text(std::string_view key, std::string_view text);
  void add_bool(std::string_view key, bool v);
  void add_null(std::string_view key);
  std::string json() const { return "{" + body_ + "}"; }

 private:
  void key(std::string_view k);
  std::string body_;
};

// What the encoder measured for a frame. `type_key` is "type" in the files, "frame_type" in
// the server's message (whose "type" names the message). rendered_fraction is the share of
// pixels R_M ray-cast, which the caller knows (1 for a full render, the residual otherwise).
template <class Sink>
void write_frame_stats(const FrameStats& s, double rendered_fraction, Sink& out,
                       std::string_view type_key = "type") {
  out.add_uint("frame", s.frame);
  out.add_text(type_key, frame_type_name(s.type));
  out.add_uint("bytes", s.bytes);
  out.add_real("bpp", s.bpp, kFractionDecimals);
  out.add_real("residual_fraction", s.residual_fraction, kFractionDecimals);
  out.add_uint("residual_pixels", s.residual_pixels);
  out.add_real("encode_ms", s.encode_ms, kMsDecimals);
  out.add_real("ri_ms", s.ri_ms, kMsDecimals);
  out.add_real("rm_ms", s.rm_ms, kMsDecimals);
  out.add_real("entropy_ms", s.entropy_ms, kMsDecimals);
  out.add_real("rendered_fraction", rendered_fraction, kFractionDecimals);
  if (s.hidden) out.add_bool("hidden", true);
}

// The possible hits by reason, one key per reason: possible_reason_name() (epipolar_walk.h).
template <class Sink>
void write_reason_counts(const FrameStats& s, Sink& out) {
  for (int r = 1; r < kPossibleReasonCount; ++r)
    out.add_uint(possible_reason_name(static_cast<PossibleReason>(r)), s.reasons[r]);
}

// A P-frame offered several references (FrameStats::offered_references): how many it lists,
// the view change from the first two offered and the walk of each listed one, and the possible
// hits its first walk left (less residual_pixels: what the second settled). Nothing for others.
template <class Sink>
void write_reference_stats(const FrameStats& s, Sink& out) {
  if (s.offered_references < 2) return;
  out.add_uint("references", s.references);
  out.add_uint("offered_references", s.offered_references);
  out.add_real("first_degrees", s.reference_degrees[0], kMsDecimals);
  out.add_real("second_degrees", s.reference_degrees[1], kMsDecimals);
  out.add_real("first_walk_ms", s.reference_walk_ms[0], kMsDecimals);
  out.add_real("second_walk_ms", s.reference_walk_ms[1], kMsDecimals);
  out.add_uint("first_possible_hits", s.first_possible_hits);
}

// The derived frame against a full render (encode --psnr). JSON has no infinity: an exact
// frame (an I-frame) reports null.
template <class Sink>
void write_psnr(double psnr_db, double full_render_ms, Sink& out) {
  if (psnr_db > 1e9)
    out.add_null("psnr_db");
  else
    out.add_real("psnr_db", psnr_db, kPsnrDecimals);
  out.add_real("full_render_ms", full_render_ms, kMsDecimals);
}

// What the decoder measured for a frame: the same keys as the encoder's for the same
// quantities (bytes: the whole record).
template <class Sink>
void write_decoded_frame_stats(const DecodedFrame& f, double decode_ms, Sink& out) {
  out.add_uint("frame", f.frame_number);
  out.add_text("type", frame_type_name(f.type));
  out.add_uint("bytes", f.record_bytes);
  out.add_uint("residual_pixels", f.residual_pixels);
  out.add_real("decode_ms", decode_ms, kMsDecimals);
  if (f.hidden) out.add_bool("hidden", true);
}

}  // namespace ibrac
