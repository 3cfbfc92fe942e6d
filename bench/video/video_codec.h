// The video benchmark's one interface for every codec (libjxl's benchmark_codec.h is the model):
// an adapter takes the sequence of ground-truth frames (R_M's full renders of a camera path),
// codes it, and hands each decoded frame back in display order. The adapter reports bytes and
// times only; quality is measured outside it, by the harness, with psnr_rgb, so that IBRAC and
// every external codec are judged by the same code.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/image.h"
#include "base/status.h"
#include "render/model_renderer.h"

namespace ibrac::video {

// The source every codec sees. `frames[i]` is R_M's full render of `cameras[i]`.
struct Sequence {
  std::shared_ptr<const ModelRenderer> renderer;
  std::vector<Camera> cameras;
  std::vector<ColorImage> frames;
  int width = 0, height = 0;
  // Wall time of the full renders above: what a server that streams video pays before its
  // encoder sees a frame. IBRAC renders only its residual pixels and I-frames instead.
  double render_seconds = 0;
};

struct CodingReport {
  size_t total_bytes = 0;           // the whole stream, headers included
  std::vector<size_t> frame_bytes;  // per frame in display order; empty when unknown
  std::vector<char> frame_types;    // 'I', 'P', 'B' ('?' when unknown); empty when unknown
  double encode_seconds = 0;        // the codec's own work, rendering excluded
  double server_seconds = 0;        // everything the server does, rendering included
  double decode_seconds = 0;
};

// Receives decoded frame `index` (display order); returns an error to stop the run.
using FrameSink = std::function<Status(size_t index, const ColorImage& decoded)>;

class VideoCodec {
 public:
  virtual ~VideoCodec() = default;
  virtual std::string name() const = 0;     // e.g. "libx264"
  virtual std::string setting() const = 0;  // e.g. "crf23 medium"
  // Codes `seq`, decodes it, and calls `sink` once per frame in display order.
  virtual StatusOr<CodingReport> run(const Sequence& seq, const FrameSink& sink) = 0;
};

// IBRAC with the default EncoderConfig; the decoder's frames are checked against the encoder's.
std::unique_ptr<VideoCodec> make_ibrac_codec();

struct FfmpegOptions {
  std::string work_dir;  // where the coded files and ffmpeg's logs go
  int threads = 2;
  bool keep_files = false;
};

// The external codecs through Debian's ffmpeg: MPEG-2, H.264, H.265 and AV1 at a few settings.
std::vector<std::unique_ptr<VideoCodec>> make_ffmpeg_codecs(const FfmpegOptions& options);

}  // namespace ibrac::video
