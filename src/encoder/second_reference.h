// Whether a P-frame lists the second reference it could (issue 10). A listed reference is
// walked on every pixel, by the server and again by every client (bitstream.md 6.7), and R_I's
// cost grows steeply with the view change from the reference (ri_bench builtin:volume: 39 / 57
// / 171 ns a pixel at 2 / 10 / 30 degrees); the second is the farther one. What it buys is R_M
// on the possible hits of the first walk that the second settles, and their residual bytes.
// So the encoder walks the first reference, then lists the second only when what it can save,
// R_M and residual bytes, outweighs the two walks it costs (server and client), each estimated
// from what this encoder measured on its earlier P-frames. The stream format does not change: a
// record lists one or two references, both valid; a decoder needs nothing new.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

namespace ibrac {

enum class SecondReference : uint8_t {
  kAlways,      // every second reference offered (the policy before issue 10's h50)
  kNever,       // the nearest reference alone
  kWhenItPays,  // second_reference_pays()
};
// "always", "never", "pays"; parse: false for another word.
std::string_view second_reference_name(SecondReference p);
bool parse_second_reference(std::string_view word, SecondReference* out);

// R_I's relative cost a pixel at a view change of `degrees` from the reference: piecewise
// linear through ri_bench's builtin:volume figures (35, 39, 57, 171 ns at 0, 2, 10, 30 degrees),
// extended beyond 30 with the last slope. Only its ratios are used (the scene's own level
// comes from the walks measured: SecondReferenceCosts::walk_scale).
double walk_cost_shape(double degrees);

// What one frame's decision knows. Times in ms, pixels counted.
struct SecondReferenceInputs {
  double first_degrees = 0;          // view change from the first (nearest) reference
  double second_degrees = 0;         // and from the second
  double first_walk_ms = 0;          // this frame's walk of the first, just measured
  uint32_t first_possible_hits = 0;  // what the first walk leaves to R_M
};

// The session's running estimates, updated after every P-frame (observe_*). Until a quantity
// has been measured it is unknown (< 0), and the decision lists the second, which measures it.
class SecondReferenceCosts {
 public:
  // A P-frame's R_M and record: `rm_ms` and `bytes` for `possible_hits` pixels (none: no
  // sample).
  void observe_render(double rm_ms, size_t bytes, uint32_t possible_hits);
  // A listed second: its walk took `walk_ms` at `degrees`, against the first's `first_walk_ms`
  // at `first_degrees`; of the first's `first_possible_hits`, `left` remained possible hits.
  // A walk measured faster than the estimate is taken whole: other work on the machine only
  // ever lengthens a measured time, so the lower one is the likelier truth (one walk slowed
  // 100 times by descheduling must not switch the second off for the session).
  void observe_second(const SecondReferenceInputs& in, double walk_ms, uint32_t left);
  // An offered second the rule left out (nothing measured about it).
  void observe_declined() { ++declined_in_a_row_; }
  // Left out kRemeasureAfter times in a row: its costs are measured again (the rule lists it
  // once), since only a listed second is measured and estimates can go stale.
  bool due_for_measurement() const { return declined_in_a_row_ >= kRemeasureAfter; }
  static constexpr int kRemeasureAfter = 16;

  double rm_ms_per_hit() const { return rm_ms_per_hit_; }
  // A P-frame's bytes per possible hit (the record's header counted in: the conservative side).
  double bytes_per_hit() const { return bytes_per_hit_; }
  // The share of the first walk's possible hits that a second settles.
  double settled_share() const { return settled_share_; }
  // Measured second walk / the first walk scaled by walk_cost_shape: how far the shape is off
  // for this scene (1 until measured).
  double walk_scale() const { return walk_scale_ < 0 ? 1.0 : walk_scale_; }

 private:
  double rm_ms_per_hit_ = -1;
  double bytes_per_hit_ = -1;
  double settled_share_ = -1;
  double walk_scale_ = -1;
  int declined_in_a_row_ = 0;
};

// How much a client's walk of a reference weighs against the server's: natively the same walk
// (the browser's is slower still, 2.3 times native in Chromium: this is the conservative side).
inline constexpr double kClientWalkWeight = 1.0;
// What a byte of a P-frame weighs against latency, in ms: 5 ms a kB. With it the second is left
// out first where it settles few pixels for a far walk (a window's ends) and kept where it
// settles most (its middle): on builtin:volume's `encode --references 2` path 8 of 19 P-frames
// keep it, for P-frames 1.5 times always's bytes and 0.66 times never's (docs/results.md, "The
// second reference only when it pays"). 20 ms a kB kept it in 14-17 of 19.
inline constexpr double kByteWeightMs = 0.005;

// The rule: list the second when its estimated saving, R_M and bytes (at kByteWeightMs) on the
// share of the first's possible hits it settles, exceeds its estimated cost, its walk (the
// first's time scaled by walk_cost_shape and walk_scale) on the server plus kClientWalkWeight
// of it on the client.
// Unmeasured R_M cost or share, or due_for_measurement(): true (the second is listed and
// measured).
bool second_reference_pays(const SecondReferenceInputs& in, const SecondReferenceCosts& costs);

// The estimated cost and saving of the rule, in ms (for the stats and the tests).
double second_walk_estimate_ms(const SecondReferenceInputs& in, const SecondReferenceCosts& costs);
double second_saving_estimate_ms(const SecondReferenceInputs& in,
                                 const SecondReferenceCosts& costs);

}  // namespace ibrac
