// The IBRAC transport: the Encoder's records as they are (bitstream.md). At rest it sends an
// I-frame that is lossless, exactly R_M's render, whatever --near (the `exact` flag,
// bitstream.md 5.5), and the new reference; on a key-frame request an I-frame within --near.
#include "base/hash.h"
#include "decoder/predicted_frame.h"
#include "server/session_stream.h"

namespace ibrac::server {
namespace {

class IbracStream final : public SessionStream {
 public:
  explicit IbracStream(std::unique_ptr<Encoder> encoder) : encoder_(std::move(encoder)) {}

  Transport transport() const override { return Transport::kIbrac; }
  std::string codec_string() const override { return ""; }
  std::vector<uint8_t> sequence_header() const override { return encoder_->sequence_header(); }
  Aabb bounds() const override { return encoder_->header().bounds; }

  StatusOr<SessionFrame> encode(const Camera& camera) override {
    const bool intra = intra_due_;
    intra_due_ = false;
    return to_session_frame(encoder_->encode(camera, intra));
  }
  StatusOr<SessionFrame> encode_rest(const Camera& camera,
                                     const std::atomic<bool>* cancel) override {
    StatusOr<SessionFrame> frame = to_session_frame(encoder_->encode_rest(camera, cancel));
    if (frame.ok()) intra_due_ = false;
    return frame;
  }
  StatusOr<SessionFrame> encode_deferring(const Camera& camera, double max_fraction,
                                          bool* reference_due) override {
    const bool intra = intra_due_;
    intra_due_ = false;
    return to_session_frame(
        encoder_->encode_deferring_reference(camera, intra, max_fraction, reference_due));
  }
  WalkParams walk_params() const override { return walk_params_of(encoder_->header()); }
  StatusOr<std::optional<SessionFrame>> adopt_reference(Reference reference, bool hidden) override {
    StatusOr<SessionFrame> f =
        to_session_frame(encoder_->encode_reference(std::move(reference), 0, hidden));
    if (!f.ok()) return f.status();
    return std::optional<SessionFrame>(std::move(*f));
  }
  void request_key_frame() override { intra_due_ = true; }
  std::unique_ptr<SessionStream> clone() const override {
    auto copy = std::make_unique<IbracStream>(std::make_unique<Encoder>(*encoder_));
    copy->intra_due_ = intra_due_;
    return copy;
  }

 private:
  static StatusOr<SessionFrame> to_session_frame(StatusOr<EncodedFrame> frame) {
    if (!frame.ok()) return frame.status();
    SessionFrame f;
    f.bytes = std::move(frame->record);
    f.stats = frame->stats;
    f.hash = hex64(frame_hash(frame->derived));
    const bool intra = f.stats.type == FrameType::kIntra;
    f.kind = f.stats.exact ? FrameKind::kExact : FrameKind::kDerived;
    f.key = intra;
    f.rendered_fraction = intra ? 1.0 : f.stats.residual_fraction;
    f.hidden = f.stats.hidden;
    return f;
  }

  std::unique_ptr<Encoder> encoder_;
  bool intra_due_ = false;
};

}  // namespace

StatusOr<std::unique_ptr<SessionStream>> create_ibrac_stream(
    std::shared_ptr<const ModelRenderer> renderer, int width, int height,
    const EncoderConfig& config) {
  IBRAC_ASSIGN_OR_RETURN(std::unique_ptr<Encoder> encoder,
                         Encoder::create(std::move(renderer), width, height, config));
  return std::unique_ptr<SessionStream>(new IbracStream(std::move(encoder)));
}

}  // namespace ibrac::server
