// The IBRAC transport: the Encoder's records as they are (bitstream.md). At rest it sends an
// I-frame that is lossless, exactly R_M's render, whatever --near (the `exact` flag,
// bitstream.md 5.5), and the new reference; on a key-frame request an I-frame within --near.
//
// With several reference slots (EncoderConfig::max_references > 1, `serve --references`) the
// stream keeps that many references, as the client's decoder does, and predicts each P-frame
// from the nearest of them (and a second within --max-angle, which the Encoder lists as
// --second-reference says: encoder/second_reference.h), reusing a reference when the camera
// comes back near it (reference_slots.h). With one slot it is the Encoder's own
// reference policy on slot 0.
#include <algorithm>

#include "base/hash.h"
#include "decoder/predicted_frame.h"
#include "server/reference_slots.h"
#include "server/session_stream.h"

namespace ibrac::server {
namespace {

class IbracStream final : public SessionStream {
 public:
  IbracStream(std::unique_ptr<Encoder> encoder, const EncoderConfig& config)
      : encoder_(std::move(encoder)), config_(config) {
    config_.ri_runner = {};  // the encoder has its own copy; this one only reads the policy
  }

  Transport transport() const override { return Transport::kIbrac; }
  std::string codec_string() const override { return ""; }
  std::vector<uint8_t> sequence_header() const override { return encoder_->sequence_header(); }
  Aabb bounds() const override { return encoder_->header().bounds; }

  StatusOr<SessionFrame> encode(const Camera& camera) override {
    const bool intra = intra_due_;
    intra_due_ = false;
    if (several()) {
      bool due = false;
      return encode_from_slots(camera, intra, config_.max_residual, false, &due);
    }
    return to_session_frame(encoder_->encode(camera, intra), true);
  }
  StatusOr<SessionFrame> encode_rest(const Camera& camera,
                                     const std::atomic<bool>* cancel) override {
    const uint8_t slot = several() ? slot_for(camera) : 0;
    StatusOr<SessionFrame> frame =
        to_session_frame(encoder_->encode_rest(camera, cancel, slot), false);
    if (frame.ok()) intra_due_ = false;
    return frame;
  }
  StatusOr<SessionFrame> encode_deferring(const Camera& camera, double max_fraction,
                                          bool* reference_due) override {
    const bool intra = intra_due_;
    intra_due_ = false;
    if (several()) return encode_from_slots(camera, intra, max_fraction, true, reference_due);
    return to_session_frame(
        encoder_->encode_deferring_reference(camera, intra, max_fraction, reference_due), true);
  }
  WalkParams walk_params() const override { return walk_params_of(encoder_->header()); }
  StatusOr<std::optional<SessionFrame>> adopt_reference(Reference reference, bool hidden) override {
    const uint8_t slot = several() ? slot_for(reference.camera) : 0;
    StatusOr<SessionFrame> f =
        to_session_frame(encoder_->encode_reference(std::move(reference), slot, hidden), false);
    if (!f.ok()) return f.status();
    return std::optional<SessionFrame>(std::move(*f));
  }
  void request_key_frame() override { intra_due_ = true; }
  void defer_hashes(bool on) override { defer_hashes_ = on; }
  StatusOr<std::string> finish_hash() override {
    if (!pending_) return Status(StatusCode::kInternal, "no frame awaits its hash");
    const uint64_t h = frame_hash(*pending_);
    pending_.reset();
    return hex64(h);
  }
  std::vector<Camera> held_cameras() const override {
    std::vector<Camera> out;
    for (const Camera* c : held())
      if (c) out.push_back(*c);
    return out;
  }
  std::unique_ptr<SessionStream> clone() const override {
    auto copy = std::make_unique<IbracStream>(std::make_unique<Encoder>(*encoder_), config_);
    copy->intra_due_ = intra_due_;
    copy->defer_hashes_ = defer_hashes_;
    copy->pending_ = pending_;
    return copy;
  }

 private:
  bool several() const { return encoder_->header().max_references > 1; }

  std::vector<const Camera*> held() const {
    std::vector<const Camera*> cams;
    for (int s = 0; s < encoder_->header().max_references; ++s) {
      const std::optional<Reference>& r = encoder_->slot(static_cast<size_t>(s));
      cams.push_back(r ? &r->camera : nullptr);
    }
    return cams;
  }
  uint8_t slot_for(const Camera& camera) const {
    return slot_for_new_reference(held(), camera, encoder_->header().bounds.center());
  }
  StatusOr<SessionFrame> new_reference(const Camera& camera) {
    return to_session_frame(encoder_->encode_placed_reference(camera, encoder_->next_frame_number(),
                                                              slot_for(camera), false),
                            true);
  }

  // The reference policy over the held slots (reference_slots.h). `defer` (references in the
  // background): a P-frame unless R_I leaves more than `max_fraction`, saying in `*due` when
  // the policy wants a new reference; else an I-frame as soon as the policy wants one.
  StatusOr<SessionFrame> encode_from_slots(const Camera& camera, bool intra, double max_fraction,
                                           bool defer, bool* due) {
    *due = false;
    if (camera.width != encoder_->header().width || camera.height != encoder_->header().height)
      return invalid_argument("camera size does not match the stream");
    const ReferenceChoice choice =
        choose_references(held(), camera, encoder_->header().bounds.center(), config_.max_angle,
                          kMaxServedReferencesPerFrame);
    if (intra || choice.slots.empty() || (!defer && choice.new_reference_due))
      return new_reference(camera);
    IBRAC_ASSIGN_OR_RETURN(
        std::optional<EncodedFrame> p,
        encoder_->encode_predicted_within(camera, encoder_->next_frame_number(), choice.slots,
                                          std::max(max_fraction, 0.0)));
    if (!p) return new_reference(camera);
    *due = defer && (choice.new_reference_due || p->stats.residual_fraction > config_.max_residual);
    return to_session_frame(std::move(*p), true);
  }

  // The frame and its hash; a frame of encode() or encode_deferring() (`may_defer`) leaves the
  // hash to finish_hash() when defer_hashes is on (a hidden reference never does: it is not
  // the frame the client waits for).
  StatusOr<SessionFrame> to_session_frame(StatusOr<EncodedFrame> frame, bool may_defer) {
    if (!frame.ok()) return frame.status();
    SessionFrame f;
    f.bytes = std::move(frame->record);
    f.stats = frame->stats;
    f.hash_follows = may_defer && defer_hashes_ && !frame->stats.hidden;
    if (f.hash_follows)
      pending_ = std::move(frame->derived);
    else
      f.hash = hex64(frame_hash(frame->derived));
    const bool intra = f.stats.type == FrameType::kIntra;
    f.kind = f.stats.exact ? FrameKind::kExact : FrameKind::kDerived;
    f.key = intra;
    f.rendered_fraction = intra ? 1.0 : f.stats.residual_fraction;
    f.hidden = f.stats.hidden;
    return f;
  }

  std::unique_ptr<Encoder> encoder_;
  EncoderConfig config_;
  bool intra_due_ = false;
  bool defer_hashes_ = false;
  std::optional<ColorImage> pending_;  // the frame whose hash follows (defer_hashes)
};

}  // namespace

StatusOr<std::unique_ptr<SessionStream>> create_ibrac_stream(
    std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config) {
  IBRAC_ASSIGN_OR_RETURN(std::unique_ptr<Encoder> encoder,
                         Encoder::create(std::move(renderer), width, height, config));
  return std::unique_ptr<SessionStream>(new IbracStream(std::move(encoder), config));
}

}  // namespace ibrac::server
