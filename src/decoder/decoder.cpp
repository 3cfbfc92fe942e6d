#include "decoder/decoder.h"

#include <algorithm>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "decoder/intra_codec.h"
#include "decoder/predicted_frame.h"
#include "decoder/quick_preview.h"
#include "decoder/range_coder.h"
#include "decoder/record_framing.h"
#include "decoder/reference_choice.h"
#include "decoder/view_dependent.h"

namespace ibrac {

Status Decoder::set_sequence_header(std::span<const uint8_t> bytes) {
  SequenceHeader h;
  IBRAC_RETURN_IF_ERROR(parse_sequence_header(bytes, &h));
  const uint64_t pixels = static_cast<uint64_t>(h.width) * static_cast<uint64_t>(h.height);
  if (pixels > options_.max_pixels)
    return limit_exceeded(
        "sequence header: " + std::to_string(h.width) + "x" + std::to_string(h.height) +
        " is more pixels than this decoder's limit of " + std::to_string(options_.max_pixels));
  header_ = h;
  slots_.assign(static_cast<size_t>(h.max_references), std::nullopt);
  slot_generation_.assign(static_cast<size_t>(h.max_references), 0);
  for (KeptWalk& k : kept_) k.valid = false;
  walk_second_ahead_ = true;
  newest_slot_ = -1;
  return Status::Ok();
}

Status Decoder::decode_frame(std::span<const uint8_t> record, uint64_t offset, DecodedFrame* out) {
  if (!header_) return invalid_argument("frame before the sequence header");
  const SequenceHeader& seq = *header_;
  FrameHeader fh;
  IBRAC_RETURN_IF_ERROR(parse_frame_record(record, offset, seq, &fh));
  const std::string where =
      "frame " + std::to_string(fh.frame_number) + " at byte " + std::to_string(offset);
  const size_t n = static_cast<size_t>(seq.width) * seq.height;
  out->frame_number = fh.frame_number;
  out->type = fh.type;
  out->camera = fh.camera;
  out->record_bytes = record.size();
  out->residual_pixels = 0;
  out->hidden = fh.hidden;
  out->stored_slot = -1;
  out->predicted_walks = 0;
  // Section 5.5: the frame's color bound.
  const int near = fh.exact ? 0 : seq.near;

  if (fh.type == FrameType::kIntra) {
    // Section 4.1, into the spare reference (its storage reused; a slot takes it only once
    // the frame is whole, so that a damaged frame changes no reference).
    Reference& ref = spare_;
    ref.frame_number = fh.frame_number;
    ref.camera = fh.camera;
    ref.color.width = seq.width;
    ref.color.height = seq.height;
    ref.color.pixels.assign(n, Rgb8{});
    ref.depth_code.assign(n, 0);
    ref.view_dependent.clear();
    RangeDecoder rc(fh.payload.data(), fh.payload.size());
    const uint32_t max_code = (1u << seq.depth_bits) - 1u;
    if (!code_intra(rc, seq.width, seq.height, max_code, ref.depth_code.data(),
                    ref.color.pixels.data(), near))
      return corrupt(where + ": I-frame payload is damaged or truncated");
    if (fh.view_dependent) {
      ref.view_dependent.assign(n, 0);
      code_view_flags(rc, seq.width, seq.height, ref.depth_code.data(), ref.view_dependent.data());
    }
    if (rc.failed()) return corrupt(where + ": I-frame payload is damaged or truncated");
    out->color = ref.color;
    if (fh.store) {
      finish_reference(seq.bounds, seq.background, seq.depth_bits, &ref, rows());
      store_spare(fh.store_slot);
      out->stored_slot = fh.store_slot;
    }
    return Status::Ok();
  }

  // Sections 3.2 and 4.2: every reference the frame names must be in its slot.
  std::vector<const Reference*> refs;
  for (const ReferenceName& name : fh.references) {
    const std::optional<Reference>& slot = slots_[name.slot];
    if (!slot || slot->frame_number != name.frame_number)
      return corrupt(
          where + ": references frame " + std::to_string(name.frame_number) + " in slot " +
          std::to_string(name.slot) + ", which " +
          (slot ? "holds frame " + std::to_string(slot->frame_number) : std::string("is empty")) +
          " (a lost or damaged reference)");
    refs.push_back(&*slot);
  }
  // predict()'s second walk: did the server name both references when it could have?
  if (predict_max_angle_ >= 0) {
    if (served_references(fh.camera, predict_max_angle_).slots.size() >= 2)
      walk_second_ahead_ = fh.references.size() >= 2;
  }
  const WalkParams params = walk_params_of(seq);
  // The frame's buffers are the previous frame's, reused: allocating and zeroing them anew cost
  // a third of a P-frame's decode in page faults and memset (docs/results.md, session 8).
  PredictedFrame& pf = scratch_;
  // R_I (section 6.7): the walk against each reference, taken from predict() when it ran one for
  // this camera and this reference, then combined: prepare_predicted_frame's steps, in its order.
  if (more_walks_.size() < refs.size() - 1) more_walks_.resize(refs.size() - 1);
  std::vector<const Extraction*> more;
  for (size_t k = 0; k < refs.size(); ++k) {
    Extraction* walk = k == 0 ? &pf.extraction : &more_walks_[k - 1];
    if (k > 0) more.push_back(walk);
    if (KeptWalk* kept = kept_walk(fh.camera, fh.references[k].slot)) {
      std::swap(*walk, kept->walk);  // the kept walk's storage becomes the next one's
      kept->valid = false;
      ++out->predicted_walks;
    } else {
      extract_one(*refs[k], params, fh.camera, rows(), walk);
    }
  }
  combine_extractions(more, params.tolerance, &pf.extraction);
  finish_predicted_frame(params, fh.camera, fh.store, rows(), &pf);
  pf.view_dependent.clear();
  ResidualFrame rf = pf.residual_frame(seq.background);
  RangeDecoder rc(fh.payload.data(), fh.payload.size());
  if (!code_residual(rc, rf, pf.extraction.possible_hits, {}, {}, near))
    return corrupt(where + ": residual payload is damaged or truncated");
  // A frame not kept has no depth codes (all 0 in finish_predicted_frame_plain's terms), for
  // which the flags are 0 and no bit is read: its flags are skipped, as they change nothing.
  if (fh.view_dependent && fh.store) {
    pf.view_dependent.assign(n, 0);
    code_residual_view_flags(rc, seq.width, pf.extraction.possible_hits, pf.depth_code.data(),
                             pf.view_dependent.data());
  }
  if (rc.failed()) return corrupt(where + ": residual payload is damaged or truncated");
  out->residual_pixels = static_cast<uint32_t>(pf.extraction.possible_hits.size());
  // One copy of the frame at most: a frame kept as a reference gives its buffers to the spare
  // reference and is copied out once; any other is swapped out, and the caller's previous
  // frame's storage becomes the next extraction's (a caller that reuses its DecodedFrame, as
  // every one here does, allocates nothing).
  if (fh.store) {
    out->color = pf.extraction.color;
    derive_reference_taking(&pf, fh.frame_number, fh.camera, params, &spare_, rows());
    store_spare(fh.store_slot);
    out->stored_slot = fh.store_slot;
  } else {
    std::swap(out->color, pf.extraction.color);
  }
  return Status::Ok();
}

void Decoder::store_spare(int slot) {
  std::optional<Reference>& s = slots_[static_cast<size_t>(slot)];
  if (s)
    std::swap(*s, spare_);  // the dropped reference's storage is the next frame's
  else
    s.emplace(std::move(spare_));
  slot_generation_[static_cast<size_t>(slot)] = ++generations_;
  newest_slot_ = slot;
  walk_second_ahead_ = true;  // a new pair: predict() walks both again (see predict)
}

namespace {

// A double's bits (memcpy: emscripten's standard library has no std::bit_cast).
uint64_t bits_of(double v) {
  uint64_t b;
  std::memcpy(&b, &v, sizeof b);
  return b;
}

// Bit for bit, not by value: +0 and -0 (or two NaNs) are different cameras to R_I's rounding.
bool same_bits(const Vec3& a, const Vec3& b) {
  return bits_of(a.x) == bits_of(b.x) && bits_of(a.y) == bits_of(b.y) &&
         bits_of(a.z) == bits_of(b.z);
}

bool same_bits(const Camera& a, const Camera& b) {
  return a.width == b.width && a.height == b.height && same_bits(a.position, b.position) &&
         same_bits(a.right, b.right) && same_bits(a.up, b.up) && same_bits(a.forward, b.forward) &&
         bits_of(a.focal) == bits_of(b.focal);
}

}  // namespace

Decoder::KeptWalk* Decoder::kept_walk(const Camera& camera, int slot) {
  for (KeptWalk& k : kept_)
    if (k.valid && k.slot == slot && k.generation == slot_generation_[static_cast<size_t>(slot)] &&
        same_bits(k.camera, camera))
      return &k;
  return nullptr;
}

size_t Decoder::kept_walks() const {
  size_t n = 0;
  for (const KeptWalk& k : kept_) n += k.valid ? 1 : 0;
  return n;
}

ReferenceChoice Decoder::served_references(const Camera& camera, double max_angle) const {
  std::vector<const Camera*> held(slots_.size(), nullptr);
  for (size_t s = 0; s < slots_.size(); ++s)
    if (slots_[s]) held[s] = &slots_[s]->camera;
  return choose_references(held, camera, header_->bounds.center(), max_angle,
                           kMaxServedReferencesPerFrame);
}

Status Decoder::predict(const Camera& camera, double max_angle) {
  if (!header_) return invalid_argument("predict before the sequence header");
  const SequenceHeader& seq = *header_;
  if (camera.width != seq.width || camera.height != seq.height)
    return invalid_argument("predict camera size differs from the stream's");
  if (!framing::stream_camera_valid(camera))
    return invalid_argument(
        "predict camera is not finite with an orthonormal basis, positive focal and a position "
        "within 1e12 of the origin");
  ++predictions_;
  predict_max_angle_ = max_angle;
  const ReferenceChoice choice = served_references(camera, max_angle);
  const WalkParams params = walk_params_of(seq);
  const size_t walks = std::min(choice.slots.size(), walk_second_ahead_ ? size_t{2} : size_t{1});
  for (size_t i = 0; i < walks; ++i) {
    const uint8_t slot = choice.slots[i];
    if (KeptWalk* kept = kept_walk(camera, slot)) {
      kept->made = predictions_;  // asked for again: the newest, the last to give way
      continue;
    }
    KeptWalk* k = nullptr;
    for (KeptWalk& w : kept_)
      if (!w.valid && !k) k = &w;
    if (!k && kept_.size() < kMaxKeptWalks) k = &kept_.emplace_back();
    if (!k)
      k = &*std::min_element(kept_.begin(), kept_.end(),
                             [](const KeptWalk& a, const KeptWalk& b) { return a.made < b.made; });
    k->valid = false;
    extract_one(*slots_[static_cast<size_t>(slot)], params, camera, rows(), &k->walk);
    k->camera = camera;
    k->slot = slot;
    k->generation = slot_generation_[static_cast<size_t>(slot)];
    k->made = predictions_;
    k->valid = true;
    ++walks_run_ahead_;
  }
  return Status::Ok();
}

namespace {

// A preview pixel R_I could not settle, to be filled from its neighbours: a possible hit with
// no estimate, or a depth-jump crossing, whose estimate is the nearer surface's edge colour.
// Filling those from the nearer surface stretches every silhouette into a streak across the
// region the new view uncovers; what the new view sees there is, far more often, whatever
// lies behind (docs/results.md, "Preview fill": 2 to 6 dB on meshes).
bool preview_hole(const Extraction& ex, size_t i) {
  return ex.cls[i] == PixelClass::kPossibleHit &&
         (!ex.has_estimate[i] || ex.reason[i] == PossibleReason::kDepthJump);
}

}  // namespace

void fill_preview_holes(Extraction* ex) {
  const int w = ex->width, h = ex->height;
  std::vector<Rgb8>& px = ex->color.pixels;
  for (int y = 0; y < h; ++y) {
    const size_t row = static_cast<size_t>(y) * w;
    int x = 0;
    while (x < w) {
      if (!preview_hole(*ex, row + x)) {
        ++x;
        continue;
      }
      const int begin = x;
      while (x < w && preview_hole(*ex, row + x)) ++x;
      const bool has_left = begin > 0, has_right = x < w;
      if (!has_left && !has_right) {
        // A row of holes only: the row above, already filled; the first row keeps R_I's.
        if (y > 0)
          for (int k = begin; k < x; ++k) px[row + k] = px[row - w + k];
        continue;
      }
      const size_t left = row + begin - 1, right = row + x;
      const size_t from = !has_left                            ? right
                          : !has_right                         ? left
                          : ex->depth[right] > ex->depth[left] ? right
                                                               : left;
      for (int k = begin; k < x; ++k) px[row + k] = px[from];
    }
  }
}

Status preview_from_reference(const Reference& ref, const WalkParams& params, const Camera& camera,
                              const RowRunner& rows, ColorImage* out) {
  if (camera.width != ref.color.width || camera.height != ref.color.height)
    return invalid_argument("preview camera size differs from the stream's");
  Extraction ex;
  extract(ref, params, camera, rows, &ex);
  fill_preview_holes(&ex);
  *out = std::move(ex.color);
  return Status::Ok();
}

Status Decoder::preview(const Camera& camera, ColorImage* out) const {
  if (!header_) return invalid_argument("preview before the sequence header");
  if (newest_slot_ < 0 || !slots_[static_cast<size_t>(newest_slot_)])
    return invalid_argument("preview before the first reference");
  const SequenceHeader& seq = *header_;
  if (camera.width != seq.width || camera.height != seq.height)
    return invalid_argument("preview camera size differs from the stream's");
  // The newest first, so that it wins among equals.
  std::vector<const Camera*> cameras;
  std::vector<int> slot_of;
  for (int k = -1; k < static_cast<int>(slots_.size()); ++k) {
    const int slot = k < 0 ? newest_slot_ : k;
    if (k >= 0 && k == newest_slot_) continue;
    if (!slots_[static_cast<size_t>(slot)]) continue;
    cameras.push_back(&slots_[static_cast<size_t>(slot)]->camera);
    slot_of.push_back(slot);
  }
  const Vec3 center = (seq.bounds.lo + seq.bounds.hi) * 0.5;
  const int nearest = slot_of[static_cast<size_t>(nearest_camera(cameras, camera, center))];
  return preview_from_reference(*slots_[static_cast<size_t>(nearest)], walk_params_of(seq), camera,
                                rows(), out);
}

}  // namespace ibrac
