// IBRAC behind the video benchmark's interface: the project's Encoder with its default
// configuration codes the camera path (rendering with R_M only the I-frames and the residual
// pixels of P-frames), and the project's Decoder decodes the stream; its frames must equal the
// encoder's derived frames bit for bit, or the run fails.
#include <chrono>

#include "decoder/decoder.h"
#include "encoder/encoder.h"
#include "video_codec.h"

namespace ibrac::video {
namespace {

using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

class IbracCodec : public VideoCodec {
 public:
  std::string name() const override { return "ibrac"; }
  std::string setting() const override { return "default"; }

  StatusOr<CodingReport> run(const Sequence& seq, const FrameSink& sink) override {
    IBRAC_ASSIGN_OR_RETURN(auto enc,
                           Encoder::create(seq.renderer, seq.width, seq.height, EncoderConfig{}));
    Decoder dec;
    const std::vector<uint8_t> header = enc->sequence_header();
    IBRAC_RETURN_IF_ERROR(dec.set_sequence_header(header));
    CodingReport rep;
    rep.total_bytes = header.size();
    uint64_t offset = header.size();
    for (size_t i = 0; i < seq.cameras.size(); ++i) {
      const auto t0 = Clock::now();
      IBRAC_ASSIGN_OR_RETURN(EncodedFrame f, enc->encode(seq.cameras[i]));
      const double wall = seconds_since(t0);
      rep.server_seconds += wall;
      rep.encode_seconds += wall - f.stats.rm_ms / 1000.0;  // R_I and coding; R_M excluded

      const auto t1 = Clock::now();
      DecodedFrame out;
      IBRAC_RETURN_IF_ERROR(dec.decode_frame(f.record, offset, &out));
      rep.decode_seconds += seconds_since(t1);
      if (out.color.pixels != f.derived.pixels)
        return corrupt("ibrac: the decoder's frame " + std::to_string(i) +
                       " differs from the encoder's");
      IBRAC_RETURN_IF_ERROR(sink(i, out.color));

      offset += f.record.size();
      rep.total_bytes += f.record.size();
      rep.frame_bytes.push_back(f.record.size());
      rep.frame_types.push_back(frame_type_name(f.stats.type)[0]);
    }
    return rep;
  }
};

}  // namespace

std::unique_ptr<VideoCodec> make_ibrac_codec() {
  return std::make_unique<IbracCodec>();
}

}  // namespace ibrac::video
