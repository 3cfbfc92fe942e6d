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
  // Pixels R_M ray-cast for the stream over the pixels of every frame: 1 for a codec fed full
  // renders, IBRAC's I-frames plus possible hits otherwise.
  double rendered_fraction = 1;
  // Of total_bytes, for the project's streams (bitstream.md 3): the sequence header and every
  // record's fixed fields, references and CRC; and the payloads of `preview depth` records.
  size_t framing_bytes = 0;
  size_t depth_bytes = 0;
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

// What the `ibrac` program needs to code the same camera path as the harness: its options
// (--scene, --size, --path, --frames, --step, --quality).
struct IbracProgram {
  std::string binary;  // build/bin/ibrac
  std::vector<std::string> scene_args;
  std::string work_dir;
  bool keep_files = false;
};

// A whole `ibrac encode EXTRA... -o F --stats S` run, decoded by `ibrac decode F` into PNGs:
// the stream as a user writes it (any --transport), every byte of the file counted. Bytes,
// rendered fraction and server time per frame come from encode's --stats, decode time from
// decode's --stats (decoding alone, PNG writing excluded).
std::unique_ptr<VideoCodec> make_ibrac_program_codec(IbracProgram program, std::string name,
                                                     std::string setting,
                                                     std::vector<std::string> extra_args);

// A 4:2:0 picture as the pipes carry it: Y, then U, then V, rows packed.
using ToYuv420 = std::function<void(const ColorImage& rgb, std::vector<uint8_t>* planes)>;
using FromYuv420 = std::function<void(const std::vector<uint8_t>& planes, ColorImage* rgb)>;

struct FfmpegOptions {
  std::string work_dir;  // where the coded files and ffmpeg's logs go
  int threads = 2;
  bool keep_files = false;
  // The low-delay codecs only: when both are set, frames go to ffmpeg as yuv420p converted by
  // these (the video transports' own conversion) and come back the same way, so that every
  // codec of a comparison sees the same colour conversion; otherwise swscale converts.
  ToYuv420 to_yuv420;
  FromYuv420 from_yuv420;
};

// The external codecs through Debian's ffmpeg: MPEG-2, H.264, H.265 and AV1 at a few settings.
std::vector<std::unique_ptr<VideoCodec>> make_ffmpeg_codecs(const FfmpegOptions& options);

// One encoder of the rate-distortion benchmark in low-delay mode (no B-frames, no look-ahead,
// one key frame at the start), through the ffmpeg program, at one quality value.
enum class LowDelayEncoder {
  kSvtAv1,  // libsvtav1 preset 10, pred-struct=1 (low delay), lookahead=0
  kX265,    // libx265 medium, zerolatency
  kMpeg2,   // mpeg2video, fixed quantizer (quality is -q:v)
  kLibaom,  // libaom-av1 realtime cpu-used 8 lag-in-frames 0 (the transport's AV1 settings)
  kLibvpx,  // libvpx-vp9 realtime cpu-used 8 lag-in-frames 0 row-mt 1 (its VP9 settings)
  kX264,    // libx264 veryfast zerolatency (its H.264 settings)
};
// `name` is the curve's name in the tables; frames go in and out as BT.709 limited-range 4:2:0,
// the video transports' colour (docs/video-stream.md), converted by ffmpeg's swscale.
std::unique_ptr<VideoCodec> make_lowdelay_ffmpeg_codec(const FfmpegOptions& options,
                                                       LowDelayEncoder encoder, std::string name,
                                                       int quality);

}  // namespace ibrac::video
