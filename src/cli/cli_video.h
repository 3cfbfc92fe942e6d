// The video transports in the CLI (issue 8, docs/video-stream.md): `encode --transport
// av1|vp9|h264` writes a video stream ("IBRV"), and `decode` and `info` read one. Kept apart from
// cmd_encode.cpp, cmd_decode.cpp and cmd_info.cpp, which dispatch here by option and by magic.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <string>
#include <vector>

#include "base/camera.h"
#include "base/status.h"
#include "encoder/encoder.h"
#include "encoder/video_stream_encoder.h"
#include "render/model_renderer.h"
#include "render/shared_arena.h"

namespace ibrac::cli {

struct VideoEncodeCli {
  std::string transport = "ibrac";
  int crf = -1;  // -1: the codec's default of this project (default_crf)
  int64_t max_bitrate = 0;
  std::string video_out;
  double preview_spacing = kDefaultPreviewSpacing;
  int preview_scale = kDefaultPreviewScale;
  int preview_drop_bits = -1;  // -1: depth_bits - kDefaultPreviewKeptBits
  // behind: a new reference at the frame that needs one (as the .ibrac stream, and as `serve`
  // must, not knowing the camera's future); centered: each reference at the middle of the frames
  // it serves, rendered before them (references_ahead.h).
  std::string reference_placement = "centered";
};

// --transport, --crf, --max-bitrate, --video-out, --preview-spacing, --preview-scale,
// --preview-drop-bits, --reference-placement.
void add_video_encode_options(CLI::App* app, VideoEncodeCli* cli);
// Everything about the video options that needs no data (a bad command line, exit code 2): the
// video options given with --transport ibrac, a --crf outside the codec's scale, a size the
// codec refuses, a --video-out container that cannot hold the codec, more --preview-drop-bits
// than --depth-bits leaves.
Status check_video_encode_options(const CLI::App& app, const VideoEncodeCli& cli, int width,
                                  int height, int depth_bits);

// What cmd_encode.cpp already parsed and checked.
struct EncodeJob {
  std::shared_ptr<const ModelRenderer> renderer;
  std::vector<Camera> cameras;
  int width = 0, height = 0;
  EncoderConfig ibrac;
  std::string output, stats, hashes, frames_dir;
  bool psnr = false;
  SharedArena* arena = nullptr;  // R_I and R_M run on it (docs/architecture.md, "Threads")
};
Status run_encode_video(const EncodeJob& job, const VideoEncodeCli& cli);

// `ibrac decode` and `ibrac info` of a video stream (the file is already read).
struct VideoDecodeJob {
  std::string input, output, hashes, stats;
  std::string depth_hashes;  // '<frame> <hash>' of each preview depth record's decoded depth
};
Status run_decode_video(const std::vector<uint8_t>& file, const VideoDecodeJob& job,
                        int* exit_code);
Status run_info_video(const std::vector<uint8_t>& file, const std::string& input, int* exit_code);

}  // namespace ibrac::cli
