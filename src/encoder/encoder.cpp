#include "encoder/encoder.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <utility>

#include "base/check.h"
#include "decoder/intra_codec.h"
#include "decoder/magnification.h"
#include "decoder/near_quantizer.h"
#include "decoder/predicted_frame.h"
#include "decoder/view_dependent.h"
#include "encoder/range_encoder.h"
#include "encoder/uncoded_frame.h"

namespace ibrac {
namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// The size of the record and the time since `start`, once the frame is written.
void finish_stats(size_t record_bytes, int width, int height, Clock::time_point start,
                  FrameStats* st) {
  st->bytes = record_bytes;
  st->bpp = 8.0 * static_cast<double>(record_bytes) /
            (static_cast<double>(width) * static_cast<double>(height));
  st->encode_ms = ms_since(start);
}

// R_M on the possible hits only (paper Eq. 5), then their colors (and, for a frame kept as a
// reference, depth codes and, if R_M marked any, view-dependent flags: 5.6) through the
// residual coder (bitstream.md 5.4). `raw` receives the rendered colors, RGB8 in scan order,
// for the benchmark's baselines. `*flagged` says whether the payload ends with the plane.
// `frame_depth` (a frame not kept whose depth is asked for, pf prepared with depth): R_M's
// depth codes go into pf.depth_code without being coded. Without `code` (near 0) the frame gets
// what coding would give it and the payload is empty (uncoded_frame.h).
std::vector<uint8_t> render_and_code_residual(const ModelRenderer& renderer, const Camera& camera,
                                              const Rgb8& background, bool store, bool frame_depth,
                                              int near, bool code, PredictedFrame& pf,
                                              FrameStats* st, std::vector<uint8_t>* raw,
                                              bool* flagged) {
  const std::vector<uint32_t>& residual = pf.extraction.possible_hits;
  const auto rm_start = Clock::now();
  std::vector<RenderSample> samples(residual.size());
  render_pixels(renderer, camera, residual, samples);
  st->rm_ms = ms_since(rm_start);

  const auto ec_start = Clock::now();
  std::vector<Rgb8> true_color(residual.size());
  std::vector<uint16_t> true_depth(store ? residual.size() : 0);
  raw->resize(residual.size() * 3);
  for (size_t k = 0; k < residual.size(); ++k) {
    true_color[k] = samples[k].color;
    (*raw)[3 * k] = samples[k].color.r;
    (*raw)[3 * k + 1] = samples[k].color.g;
    (*raw)[3 * k + 2] = samples[k].color.b;
    if (store) true_depth[k] = quantize_depth(pf.mapping, samples[k].depth);
  }
  ResidualFrame rf = pf.residual_frame(background);
  // A frame not kept codes no depth (bitstream.md 5.4), even when its depth was asked for.
  if (!store) rf.depth_code = nullptr;
  RangeEncoder rc;
  if (code)
    (void)code_residual(rc, rf, residual, true_color, true_depth, near);
  else
    fill_residual_uncoded(rf, residual, true_color, true_depth);
  if (frame_depth)
    for (size_t k = 0; k < residual.size(); ++k)
      pf.depth_code[residual[k]] = quantize_depth(pf.mapping, samples[k].depth);
  *flagged = store && std::any_of(samples.begin(), samples.end(),
                                  [](const RenderSample& s) { return s.view_dependent; });
  if (*flagged) {
    pf.view_dependent.assign(pf.depth_code.size(), 0);
    for (size_t k = 0; k < residual.size(); ++k)
      pf.view_dependent[residual[k]] = samples[k].view_dependent ? 1 : 0;
    if (code)
      code_residual_view_flags(rc, rf.width, residual, pf.depth_code.data(),
                               pf.view_dependent.data());
    else
      settle_residual_view_flags(residual, pf.depth_code.data(), pf.view_dependent.data());
  }
  std::vector<uint8_t> payload = code ? rc.finish() : std::vector<uint8_t>();
  st->entropy_ms = ms_since(ec_start);
  return payload;
}

}  // namespace

Aabb stream_bounds(const Aabb& b) {
  const double pad = kBoundsPadding * length(b.hi - b.lo) + 1e-9;
  Aabb out;
  out.lo = b.lo - Vec3{pad, pad, pad};
  out.hi = b.hi + Vec3{pad, pad, pad};
  return out;
}

Reference render_reference(const ModelRenderer& renderer, const Camera& camera,
                           const WalkParams& stream, uint32_t frame_number) {
  return *render_reference(renderer, camera, stream, frame_number, nullptr);
}

std::optional<Reference> render_reference(const ModelRenderer& renderer, const Camera& camera,
                                          const WalkParams& stream, uint32_t frame_number,
                                          const std::atomic<bool>* cancel) {
  ColorImage color;
  DepthImage depth;
  std::vector<uint8_t> view_dependent;
  if (!render_frame(renderer, camera, &color, &depth, cancel, &view_dependent)) return std::nullopt;
  return reference_from_render(camera, std::move(color), depth, std::move(view_dependent), stream,
                               frame_number);
}

Reference reference_from_render(const Camera& camera, ColorImage color, const DepthImage& depth,
                                std::vector<uint8_t> view_dependent, const WalkParams& stream,
                                uint32_t frame_number) {
  Reference ref;
  ref.frame_number = frame_number;
  ref.camera = camera;
  ref.color = std::move(color);
  ref.view_dependent = std::move(view_dependent);
  if (!any_view_dependent(ref)) ref.view_dependent.clear();
  const DepthMapping mapping = depth_mapping_for(camera, stream.bounds, stream.depth_bits);
  ref.depth_code.resize(depth.pixels.size());
  for (size_t i = 0; i < depth.pixels.size(); ++i)
    ref.depth_code[i] = quantize_depth(mapping, depth.pixels[i]);
  finish_reference(stream.bounds, stream.background, stream.depth_bits, &ref);
  return ref;
}

Status check_encoder_config(int width, int height, const EncoderConfig& config) {
  if (width < 1 || height < 1 || width > kMaxDimension || height > kMaxDimension)
    return invalid_argument("image size " + std::to_string(width) + "x" + std::to_string(height) +
                            " is outside 1..8192");
  if (static_cast<uint64_t>(width) * static_cast<uint64_t>(height) > kDefaultMaxDecodePixels)
    return invalid_argument("--size: " + std::to_string(width) + "x" + std::to_string(height) +
                            " is more than 4096x4096 pixels, which decoders refuse by default");
  if (!(config.tolerance > 0 && config.tolerance <= 1))
    return invalid_argument("--tolerance must be in (0, 1]");
  if (!(config.max_residual > 0 && config.max_residual <= 1))
    return invalid_argument("--max-residual must be in (0, 1]");
  if (config.max_references < 1 || config.max_references > kMaxReferences)
    return invalid_argument("--references must be in 1..8");
  if (config.iframe_interval < 0) return invalid_argument("--iframe-interval must be >= 0");
  if (config.depth_bits < kMinDepthBits || config.depth_bits > kMaxDepthBits)
    return invalid_argument("--depth-bits must be in 8..16");
  if (!(config.max_angle >= 0 && config.max_angle <= 360))
    return invalid_argument("--max-angle must be in [0, 360]");
  if (config.near < 0 || config.near > kMaxNear)
    return invalid_argument("--near must be in 0.." + std::to_string(kMaxNear));
  if (!(config.max_magnification == 0 ||
        (config.max_magnification >= 1 && config.max_magnification <= kMaxMagnification)))
    return invalid_argument("--max-magnification must be 0 or in [1, 3.98]");
  if (!config.code_records && config.near != 0)
    return invalid_argument("frames without records need near 0");
  return Status::Ok();
}

StatusOr<std::unique_ptr<Encoder>> Encoder::create(std::shared_ptr<const ModelRenderer> renderer,
                                                   int width, int height, EncoderConfig config) {
  IBRAC_RETURN_IF_ERROR(check_encoder_config(width, height, config));
  SequenceHeader h;
  h.width = width;
  h.height = height;
  if (renderer->bounds().empty()) return invalid_argument("the scene's bounds are empty");
  h.bounds = stream_bounds(renderer->bounds());
  h.background = renderer->background();
  h.tolerance = config.tolerance;
  h.max_references = config.max_references;
  h.depth_bits = config.depth_bits;
  h.near = config.near;
  h.magnification = magnification_limit_code(config.max_magnification);
  return std::unique_ptr<Encoder>(new Encoder(std::move(renderer), h, config));
}

StatusOr<EncodedFrame> Encoder::encode_rest(const Camera& camera, const std::atomic<bool>* cancel,
                                            uint8_t slot) {
  if (camera.width != header_.width || camera.height != header_.height)
    return invalid_argument("camera size does not match the stream");
  if (slot >= header_.max_references) return invalid_argument("reference slot out of range");
  StatusOr<EncodedFrame> out =
      encode_intra_as(camera, next_frame_, slot, false, cancel, config_.near > 0);
  if (out.ok()) ++next_frame_;
  return out;
}

Status Encoder::take_reference(const Camera& camera, uint32_t frame_number) {
  if (camera.width != header_.width || camera.height != header_.height)
    return invalid_argument("camera size does not match the stream");
  slots_[0] = render_reference(*renderer_, camera, walk_params_of(header_), frame_number);
  frames_since_intra_ = 0;
  return Status::Ok();
}

StatusOr<EncodedFrame> Encoder::encode_intra(const Camera& camera, const std::atomic<bool>* cancel,
                                             bool exact) {
  StatusOr<EncodedFrame> out = encode_intra_as(camera, next_frame_, 0, false, cancel, exact);
  if (out.ok()) ++next_frame_;
  return out;
}

StatusOr<EncodedFrame> Encoder::encode_placed_reference(const Camera& camera, uint32_t frame_number,
                                                        uint8_t slot, bool hidden) {
  if (camera.width != header_.width || camera.height != header_.height)
    return invalid_argument("camera size does not match the stream");
  if (slot >= header_.max_references) return invalid_argument("reference slot out of range");
  StatusOr<EncodedFrame> out = encode_intra_as(camera, frame_number, slot, hidden, nullptr, false);
  if (out.ok() && !hidden) next_frame_ = frame_number + 1;
  return out;
}

StatusOr<EncodedFrame> Encoder::encode_intra_as(const Camera& camera, uint32_t frame_number,
                                                uint8_t slot, bool hidden,
                                                const std::atomic<bool>* cancel, bool exact) {
  const auto start = Clock::now();
  const auto rm_start = Clock::now();
  std::optional<Reference> rendered =
      render_reference(*renderer_, camera, walk_params_of(header_), frame_number, cancel);
  if (!rendered) return cancelled("the full render was cancelled");
  return code_intra_frame(std::move(*rendered), start, ms_since(rm_start), exact, frame_number,
                          slot, hidden);
}

EncodedFrame Encoder::code_intra_frame(Reference ref, Clock::time_point start, double rm_ms,
                                       bool exact, uint32_t frame_number, uint8_t slot,
                                       bool hidden) {
  EncodedFrame out;
  FrameStats& st = out.stats;
  st.frame = frame_number;
  st.type = FrameType::kIntra;
  st.hidden = hidden;
  st.rm_ms = rm_ms;
  const int w = header_.width, h = header_.height;
  const size_t n = static_cast<size_t>(w) * h;
  ref.frame_number = frame_number;

  const auto ec_start = Clock::now();
  const int near = exact ? 0 : header_.near;
  // The plane of 5.6 when R_M marked a pixel (a reference handed in may have none, or one of
  // another size: encode_reference checks it).
  const bool flagged = any_view_dependent(ref);
  std::vector<uint8_t> payload;
  if (config_.code_records) {
    RangeEncoder rc;
    std::vector<uint16_t> codes = ref.depth_code;
    // Coding turns `ref.color` into the reconstruction (within +-near, bitstream.md 5.5): the
    // decoder's reference, so it is ours too, with its translucent pixels found again (4.1).
    (void)code_intra(rc, w, h, (1u << header_.depth_bits) - 1u, codes.data(),
                     ref.color.pixels.data(), near);
    if (flagged) code_view_flags(rc, w, h, codes.data(), ref.view_dependent.data());
    if (near > 0) finish_reference(header_.bounds, header_.background, header_.depth_bits, &ref);
    payload = rc.finish();
  } else if (flagged) {
    // near 0: code_intra leaves the colors and codes as they are; only the plane settles.
    settle_view_flags(n, ref.depth_code.data(), ref.view_dependent.data());
  }
  st.entropy_ms = ms_since(ec_start);

  FrameHeader fh;
  fh.type = FrameType::kIntra;
  fh.exact = exact;
  fh.store = true;
  fh.hidden = hidden;
  fh.view_dependent = flagged;
  fh.store_slot = slot;
  fh.frame_number = frame_number;
  fh.camera = ref.camera;
  if (config_.code_records) out.record = write_frame_record(fh, payload);
  out.derived = ref.color;
  slots_[slot] = std::move(ref);
  frames_since_intra_ = 0;
  st.residual_fraction = 1.0;
  st.exact = near == 0;
  st.residual_pixels = static_cast<uint32_t>(n);
  finish_stats(out.record.size(), w, h, start, &st);
  return out;
}

StatusOr<EncodedFrame> Encoder::encode_reference(Reference reference, uint8_t slot, bool hidden) {
  const Camera& c = reference.camera;
  if (c.width != header_.width || c.height != header_.height || reference.color.width != c.width ||
      reference.color.height != c.height ||
      reference.depth_code.size() != reference.color.pixels.size() ||
      (!reference.view_dependent.empty() &&
       reference.view_dependent.size() != reference.color.pixels.size()))
    return invalid_argument("the reference does not match the stream");
  if (slot >= header_.max_references) return invalid_argument("reference slot out of range");
  const uint32_t number = hidden ? reference.frame_number : next_frame_;
  EncodedFrame out =
      code_intra_frame(std::move(reference), Clock::now(), 0.0, false, number, slot, hidden);
  if (!hidden) ++next_frame_;
  return out;
}

Status Encoder::adopt_reference(Reference reference) {
  const Camera& c = reference.camera;
  if (c.width != header_.width || c.height != header_.height || reference.color.width != c.width ||
      reference.color.height != c.height ||
      reference.depth_code.size() != reference.color.pixels.size() ||
      (!reference.view_dependent.empty() &&
       reference.view_dependent.size() != reference.color.pixels.size()))
    return invalid_argument("the reference does not match the stream");
  reference.frame_number = next_frame_;
  slots_[0] = std::move(reference);
  frames_since_intra_ = 0;
  return Status::Ok();
}

// The reference policy (README, docs/results.md): a new I-frame when asked, when there is no
// reference yet, every iframe_interval frames, or when the view has turned too far from the
// reference's. The residual's size is checked after R_I, in encode().
bool Encoder::intra_due(const Camera& camera, bool force_intra) const {
  const bool interval_due =
      config_.iframe_interval > 0 &&
      frames_since_intra_ + 1 >= static_cast<uint32_t>(config_.iframe_interval);
  const bool turned_away =
      slots_[0] && config_.max_angle > 0 &&
      view_change_degrees(slots_[0]->camera, camera, header_.bounds.center()) > config_.max_angle;
  return force_intra || !slots_[0] || interval_due || turned_away;
}

StatusOr<EncodedFrame> Encoder::encode(const Camera& camera, bool force_intra) {
  if (camera.width != header_.width || camera.height != header_.height)
    return invalid_argument("camera size does not match the stream");
  if (intra_due(camera, force_intra)) {
    frame_depth_requested_ = false;  // an I-frame's depth is its reference's
    return encode_intra(camera);
  }
  return encode_from_reference(camera, config_.max_residual);
}

StatusOr<EncodedFrame> Encoder::encode_deferring_reference(const Camera& camera, bool force_intra,
                                                           double max_fraction,
                                                           bool* reference_due) {
  *reference_due = false;
  if (camera.width != header_.width || camera.height != header_.height)
    return invalid_argument("camera size does not match the stream");
  if (force_intra || !slots_[0]) return encode_intra(camera);
  *reference_due = intra_due(camera, false);
  StatusOr<EncodedFrame> out = encode_from_reference(camera, std::max(max_fraction, 0.0));
  if (out.ok() && out->stats.type == FrameType::kPredicted &&
      out->stats.residual_fraction > config_.max_residual)
    *reference_due = true;
  if (out.ok() && out->stats.type == FrameType::kIntra) *reference_due = false;
  return out;
}

StatusOr<EncodedFrame> Encoder::encode_from_reference(const Camera& camera, double max_fraction) {
  const auto start = Clock::now();
  const size_t n = static_cast<size_t>(header_.width) * header_.height;
  const auto ri_start = Clock::now();
  PredictedFrame pf;
  const RowRunner rows =
      config_.ri_runner ? RowRunner(config_.ri_runner) : RowRunner(config_.threads);
  const bool frame_depth = std::exchange(frame_depth_requested_, false);
  prepare_predicted_frame(*slots_[0], walk_params_of(header_), camera,
                          config_.derived_references || frame_depth, rows, &pf);
  const double ri_ms = ms_since(ri_start);
  const double fraction =
      static_cast<double>(pf.extraction.possible_hits.size()) / static_cast<double>(n);
  if (fraction > max_fraction) {
    // Reference policy: R_I has drifted too far from the reference; start a new one.
    StatusOr<EncodedFrame> intra = encode_intra(camera);
    if (intra.ok()) intra->stats.ri_ms = ri_ms;
    return intra;
  }
  const uint8_t slot0[1] = {0};
  StatusOr<EncodedFrame> out = encode_predicted(camera, pf, start, next_frame_, slot0, frame_depth);
  if (out.ok() && frame_depth) out->depth_code = std::move(pf.depth_code);
  if (out.ok()) {
    out->stats.ri_ms = ri_ms;
    ++frames_since_intra_;
    ++next_frame_;
  }
  return out;
}

StatusOr<EncodedFrame> Encoder::encode_predicted_from(const Camera& camera, uint32_t frame_number,
                                                      std::span<const uint8_t> slots) {
  // A fraction of the pixels is never above 1: always coded.
  StatusOr<std::optional<EncodedFrame>> out =
      encode_predicted_within(camera, frame_number, slots, 1.0);
  if (!out.ok()) return out.status();
  IBRAC_CHECK(out->has_value());
  return std::move(**out);
}

StatusOr<std::optional<EncodedFrame>> Encoder::encode_predicted_within(
    const Camera& camera, uint32_t frame_number, std::span<const uint8_t> slots,
    double max_fraction) {
  if (camera.width != header_.width || camera.height != header_.height)
    return invalid_argument("camera size does not match the stream");
  if (slots.empty() || slots.size() > static_cast<size_t>(header_.max_references))
    return invalid_argument("a P-frame names 1..max_references references");
  std::vector<const Reference*> refs;
  for (uint8_t s : slots) {
    if (s >= header_.max_references || !slots_[s])
      return invalid_argument("reference slot " + std::to_string(s) + " holds no reference");
    refs.push_back(&*slots_[s]);
  }
  const auto start = Clock::now();
  PredictedFrame pf;
  FrameStats walks;
  const std::span<const uint8_t> listed = walk_listed_references(camera, refs, slots, &pf, &walks);
  const double ri_ms = ms_since(start);
  const size_t n = static_cast<size_t>(header_.width) * header_.height;
  if (static_cast<double>(pf.extraction.possible_hits.size()) >
      max_fraction * static_cast<double>(n))
    return std::optional<EncodedFrame>();
  IBRAC_ASSIGN_OR_RETURN(EncodedFrame out,
                         encode_predicted(camera, pf, start, frame_number, listed));
  FrameStats& st = out.stats;
  st.ri_ms = ri_ms;
  st.references = walks.references;
  st.offered_references = walks.offered_references;
  st.reference_degrees = walks.reference_degrees;
  st.reference_walk_ms = walks.reference_walk_ms;
  st.first_possible_hits = walks.first_possible_hits;
  second_costs_.observe_render(st.rm_ms, st.bytes, st.residual_pixels);
  next_frame_ = frame_number + 1;
  return std::optional<EncodedFrame>(std::move(out));
}

std::span<const uint8_t> Encoder::walk_listed_references(const Camera& camera,
                                                         std::span<const Reference* const> refs,
                                                         std::span<const uint8_t> slots,
                                                         PredictedFrame* pf, FrameStats* st) {
  const RowRunner rows =
      config_.ri_runner ? RowRunner(config_.ri_runner) : RowRunner(config_.threads);
  const WalkParams params = walk_params_of(header_);
  const bool with_depth = config_.derived_references;
  const Vec3 center = header_.bounds.center();
  st->offered_references = static_cast<uint8_t>(slots.size());
  for (size_t k = 0; k < std::min<size_t>(slots.size(), st->reference_degrees.size()); ++k)
    st->reference_degrees[k] = view_change_degrees(refs[k]->camera, camera, center);
  // The first walk, then the others only if the policy lists them (kAlways: every one offered;
  // else at most the second). The combination is extract_multi's, so the frame is the one
  // prepare_predicted_frame makes from the listed references.
  const auto t0 = Clock::now();
  extract_one(*refs[0], params, camera, rows, &pf->extraction);
  SecondReferenceInputs in;
  in.first_walk_ms = ms_since(t0);
  in.first_possible_hits = static_cast<uint32_t>(pf->extraction.possible_hits.size());
  st->reference_walk_ms[0] = in.first_walk_ms;
  st->first_possible_hits = in.first_possible_hits;
  size_t listed = 1;
  if (slots.size() > 1) {
    in.first_degrees = st->reference_degrees[0];
    in.second_degrees = st->reference_degrees[1];
    const SecondReference policy = config_.second_reference;
    if (policy == SecondReference::kAlways) {
      listed = slots.size();
    } else if (policy == SecondReference::kWhenItPays) {
      if (second_reference_pays(in, second_costs_))
        listed = 2;
      else
        second_costs_.observe_declined();
    }
  }
  if (listed > 1) {
    if (more_walks_.size() < listed - 1) more_walks_.resize(listed - 1);
    std::vector<const Extraction*> more;
    const auto t1 = Clock::now();
    for (size_t k = 1; k < listed; ++k) {
      extract_one(*refs[k], params, camera, rows, &more_walks_[k - 1]);
      if (k == 1) st->reference_walk_ms[1] = ms_since(t1);
      more.push_back(&more_walks_[k - 1]);
    }
    combine_extractions(more, params.tolerance, &pf->extraction);
    second_costs_.observe_second(in, st->reference_walk_ms[1],
                                 static_cast<uint32_t>(pf->extraction.possible_hits.size()));
  }
  st->references = static_cast<uint8_t>(listed);
  finish_predicted_frame(params, camera, with_depth, rows, pf);
  return slots.first(listed);
}

StatusOr<EncodedFrame> Encoder::encode_predicted(const Camera& camera, PredictedFrame& pf,
                                                 std::chrono::steady_clock::time_point start,
                                                 uint32_t frame_number,
                                                 std::span<const uint8_t> slots, bool frame_depth) {
  const bool store = config_.derived_references;
  const std::vector<uint32_t>& residual = pf.extraction.possible_hits;
  EncodedFrame out;
  FrameStats& st = out.stats;
  st.frame = frame_number;
  st.type = FrameType::kPredicted;
  for (uint32_t i : residual) ++st.reasons[static_cast<size_t>(pf.extraction.reason[i])];
  bool flagged = false;
  const std::vector<uint8_t> payload = render_and_code_residual(
      *renderer_, camera, header_.background, store, frame_depth && !store, header_.near,
      config_.code_records, pf, &st, &last_raw_residual_, &flagged);

  FrameHeader fh;
  fh.type = FrameType::kPredicted;
  fh.store = store;
  fh.view_dependent = flagged;
  fh.store_slot = store ? 0 : kNoSlot;
  fh.frame_number = frame_number;
  fh.camera = camera;
  for (uint8_t s : slots) fh.references.push_back({s, slots_[s]->frame_number});
  if (config_.code_records) out.record = write_frame_record(fh, payload);
  out.derived = pf.extraction.color;
  if (store)
    slots_[0] = reference_from_predicted(pf, frame_number, camera, walk_params_of(header_));

  const size_t n = static_cast<size_t>(header_.width) * header_.height;
  st.residual_pixels = static_cast<uint32_t>(residual.size());
  st.residual_fraction = static_cast<double>(residual.size()) / static_cast<double>(n);
  finish_stats(out.record.size(), header_.width, header_.height, start, &st);
  return out;
}

}  // namespace ibrac
