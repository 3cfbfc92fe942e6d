// `ibrac decode`: turns a .ibrac stream back into PNG frames with the decoder alone (no data
// set, no model renderer). A damaged frame is reported and skipped; decoding resumes with the
// next frame whose reference is intact, usually the next I-frame.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "base/hash.h"
#include "cli/cli_codec_options.h"
#include "cli/cli_scene_options.h"
#include "cli/cli_stream_file.h"
#include "cli/cli_video.h"
#include "cli/command.h"
#include "decoder/decoder.h"
#include "decoder/row_pool.h"
#include "decoder/video_stream.h"
#include "encoder/frame_stats_writer.h"
#include "imageio/png.h"

namespace ibrac::cli {
namespace {

struct DecodeCli {
  std::string input;
  std::string output = "decoded";
  std::string hashes;
  std::string stats;
  std::string depth_hashes;
  int threads = 0;
};

Status run_decode(const DecodeCli& cli, int* exit_code) {
  IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> file, read_stream_file(cli.input));
  if (is_video_stream(file))
    return run_decode_video(file, {cli.input, cli.output, cli.hashes, cli.stats, cli.depth_hashes},
                            exit_code);
  if (!cli.depth_hashes.empty())
    return invalid_argument("--depth-hashes: " + cli.input +
                            " is a .ibrac stream, which has no preview depth records");
  StreamIndex index;
  IBRAC_RETURN_IF_ERROR(index_stream(file, &index).with_context(cli.input));
  std::error_code ec;
  std::filesystem::create_directories(cli.output, ec);
  if (ec) return io_error(cli.output + ": cannot create directory: " + ec.message());
  std::ofstream hashes, stats;
  if (!cli.hashes.empty()) {
    hashes.open(cli.hashes);
    if (!hashes) return io_error(cli.hashes + ": cannot open for writing");
  }
  if (!cli.stats.empty()) {
    stats.open(cli.stats);
    if (!stats) return io_error(cli.stats + ": cannot open for writing");
  }
  // R_I's threads started once for the whole stream (declared first: outlives the decoder).
  const std::unique_ptr<RowPool> pool = make_decode_pool(cli.threads);
  DecoderOptions options{cli.threads};
  if (pool) options.runner = pool->runner();
  Decoder decoder(options);
  IBRAC_RETURN_IF_ERROR(decoder.set_sequence_header(file).with_context(cli.input));
  size_t damaged = index.damage.size(), written = 0;
  for (const Status& s : index.damage)
    std::fprintf(stderr, "ibrac: %s: %s\n", cli.input.c_str(), s.message().c_str());
  const bool tty = isatty(fileno(stderr));
  DecodedFrame frame;
  for (size_t k = 0; k < index.frames.size(); ++k) {
    const RecordSpan& r = index.frames[k];
    const auto t0 = std::chrono::steady_clock::now();
    const Status s = decoder.decode_frame(r.bytes, r.offset, &frame);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (!s.ok()) {
      std::fprintf(stderr, "%sibrac: %s: %s\n", tty ? "\n" : "", cli.input.c_str(),
                   s.message().c_str());
      ++damaged;
      continue;
    }
    // A hidden frame (docs/bitstream.md 3.4) is a reference only: no picture, no hash.
    if (!frame.hidden) {
      char name[32];
      std::snprintf(name, sizeof name, "frame_%04u.png", frame.frame_number);
      IBRAC_RETURN_IF_ERROR(
          write_png((std::filesystem::path(cli.output) / name).string(), frame.color));
      ++written;
      if (hashes) hashes << frame.frame_number << " " << hex64(frame_hash(frame.color)) << "\n";
    }
    if (stats) {
      StatsLine line;
      write_decoded_frame_stats(frame, ms, line);
      stats << line.json() << "\n";
    }
    if (tty) {
      std::fprintf(stderr, "\rframe %zu/%zu  %.1f ms   ", k + 1, index.frames.size(), ms);
      std::fflush(stderr);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const bool slash = !cli.output.empty() && cli.output.back() == '/';
  std::printf("%s: %zu frame%s written to %s%s", cli.input.c_str(), written,
              written == 1 ? "" : "s", cli.output.c_str(), slash ? "" : "/");
  if (damaged) std::printf(", %zu damaged or undecodable", damaged);
  std::printf("\n");
  *exit_code = damaged ? kExitFailure : kExitOk;
  return Status::Ok();
}

const bool registered = register_command(
    {30, [](CLI::App& app) -> std::function<int()> {
       auto cli = std::make_shared<DecodeCli>();
       CLI::App* sub = app.add_subcommand(
           "decode",
           "Decode a .ibrac stream or a video stream (encode --transport av1|vp9|h264) into PNG "
           "frames, with no access to the data set. Damaged frames are reported and skipped; "
           "exit code 1 if any were.");
       sub->add_option("input", cli->input, wrap_help("The .ibrac stream."))->required();
       sub->add_option("-o,--output", cli->output,
                       wrap_help("Directory for frame_NNNN.png. Default: " + cli->output));
       sub->add_option(
           "--hashes", cli->hashes,
           wrap_help("Write '<frame> <hash>' per decoded frame (as encode --hashes; for a "
                     "video frame the hash of its decoded I420 planes)."));
       sub->add_option(
           "--stats", cli->stats,
           wrap_help("Write one JSON object per frame: frame, type, bytes, residual_pixels, "
                     "decode_ms (decoding alone, without the PNG); a video stream: "
                     "frame, type (of the record), bytes, preview_depth_bytes, key, "
                     "video_decode_ms."));
       sub->add_option(
           "--depth-hashes", cli->depth_hashes,
           wrap_help("Video streams: write '<frame> <hash>' per preview depth record, the "
                     "FNV-1a 64 of its decoded depth (width x height codes after upsampling, "
                     "16-bit little-endian; docs/video-stream.md 4.2)."));
       add_threads_option(sub, &cli->threads, "R_I");
       for (const char* name : {"--stats", "--hashes", "--depth-hashes"})
         sub->get_option(name)->type_name("FILE");
       sub->get_option("--output")->type_name("DIR");
       sub->get_option("input")->type_name("STREAM");
       return [cli] {
         int code = kExitOk;
         const Status s = run_decode(*cli, &code);
         return s.ok() ? code : report(s, kExitFailure);
       };
     }});

}  // namespace
}  // namespace ibrac::cli
