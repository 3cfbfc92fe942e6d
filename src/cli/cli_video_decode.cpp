// `ibrac decode` and `ibrac info` of a video stream (docs/video-stream.md): video records
// through the native decoder (src/video/), exact records through the intra decoder, preview
// depth records checked. Damaged records are reported and skipped; after a damaged packet the
// decoder shows nothing until the next key frame, as a client does.
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "base/hash.h"
#include "cli/cli_video.h"
#include "cli/command.h"
#include "decoder/video_stream.h"
#include "encoder/frame_stats_writer.h"
#include "imageio/png.h"
#include "video/i420.h"
#include "video/video_decoder.h"

namespace ibrac::cli {
namespace {

double ms_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t).count();
}

// FNV-1a 64 of depth codes as 16-bit little-endian values, in scan order.
uint64_t depth_hash(const std::vector<uint16_t>& codes) {
  uint64_t h = fnv1a64(nullptr, 0);
  for (uint16_t c : codes) {
    const uint8_t b[2] = {static_cast<uint8_t>(c), static_cast<uint8_t>(c >> 8)};
    h = fnv1a64(b, 2, h);
  }
  return h;
}

}  // namespace

Status run_decode_video(const std::vector<uint8_t>& file, const VideoDecodeJob& job,
                        int* exit_code) {
  VideoStreamIndex index;
  IBRAC_RETURN_IF_ERROR(index_video_stream(file, &index).with_context(job.input));
  const VideoSequenceHeader& h = index.header;
  const auto codec = static_cast<video::Codec>(h.codec);
  IBRAC_ASSIGN_OR_RETURN(auto decoder, video::VideoDecoder::create(codec, h.width, h.height));
  std::error_code ec;
  std::filesystem::create_directories(job.output, ec);
  if (ec) return io_error(job.output + ": cannot create directory: " + ec.message());
  std::ofstream hashes, stats, depth_hashes;
  if (!job.depth_hashes.empty()) {
    depth_hashes.open(job.depth_hashes);
    if (!depth_hashes) return io_error(job.depth_hashes + ": cannot open for writing");
  }
  if (!job.hashes.empty()) {
    hashes.open(job.hashes);
    if (!hashes) return io_error(job.hashes + ": cannot open for writing");
  }
  if (!job.stats.empty()) {
    stats.open(job.stats);
    if (!stats) return io_error(job.stats + ": cannot open for writing");
  }
  size_t damaged = index.damage.size(), written = 0;
  for (const Status& s : index.damage)
    std::fprintf(stderr, "ibrac: %s: %s\n", job.input.c_str(), s.message().c_str());
  const bool tty = isatty(fileno(stderr));
  std::vector<uint16_t> depth;
  uint32_t depth_frame = 0;  // the last preview depth record's frame and size
  size_t depth_bytes = 0;
  uint64_t expected_offset = kSequenceHeaderSize;
  for (size_t k = 0; k < index.records.size(); ++k) {
    const RecordSpan& span = index.records[k];
    // Bytes skipped before this record (index damage) may have held a packet.
    if (span.offset != expected_offset) decoder->packet_lost();
    expected_offset = span.offset + span.bytes.size();
    VideoRecord rec;
    Status s = parse_video_record(span.bytes, span.offset, h, &rec);
    if (!s.ok()) decoder->packet_lost();
    const std::string where =
        "frame " + std::to_string(rec.frame_number) + " at byte " + std::to_string(span.offset);
    const auto t0 = std::chrono::steady_clock::now();
    ColorImage color;
    uint64_t hash = 0;
    if (s.ok()) {
      switch (rec.type) {
        case VideoRecordType::kPreviewDepth:
          s = decode_preview_depth(h, rec.depth_format, rec.payload, where, &depth);
          break;
        case VideoRecordType::kExact:
          s = decode_exact_frame(h, rec.payload, where, &color, &depth);
          hash = frame_hash(color);
          break;
        case VideoRecordType::kVideo: {
          StatusOr<video::I420Image> pic = decoder->decode(rec.payload);
          if (pic.ok()) {
            hash = video::i420_hash(*pic);
            video::i420_to_rgb(*pic, &color);
          } else {
            s = pic.status().with_context(where);
          }
          break;
        }
      }
    }
    const double ms = ms_since(t0);
    if (!s.ok()) {
      std::fprintf(stderr, "%sibrac: %s: %s\n", tty ? "\n" : "", job.input.c_str(),
                   s.message().c_str());
      ++damaged;
      continue;
    }
    if (rec.type == VideoRecordType::kPreviewDepth) {  // not a picture of its own
      if (depth_hashes) depth_hashes << rec.frame_number << " " << hex64(depth_hash(depth)) << "\n";
      depth_frame = rec.frame_number;
      depth_bytes = span.bytes.size();
      continue;
    }
    const size_t frame_depth_bytes = depth_frame == rec.frame_number ? depth_bytes : 0;
    depth_bytes = 0;
    char name[32];
    std::snprintf(name, sizeof name, "frame_%04u.png", rec.frame_number);
    IBRAC_RETURN_IF_ERROR(write_png((std::filesystem::path(job.output) / name).string(), color));
    ++written;
    if (hashes) hashes << rec.frame_number << " " << hex64(hash) << "\n";
    if (stats) {
      // "type" here is the record's type (docs/video-stream.md), not IBRAC's I/P.
      StatsLine line;
      line.add_uint("frame", rec.frame_number);
      line.add_text("type", video_record_type_name(rec.type));
      line.add_uint("bytes", span.bytes.size());
      line.add_uint("preview_depth_bytes", frame_depth_bytes);
      line.add_bool("key", rec.key);
      line.add_real("video_decode_ms", ms, kMsDecimals);
      stats << line.json() << "\n";
    }
    if (tty) {
      std::fprintf(stderr, "\rrecord %zu/%zu  %.1f ms   ", k + 1, index.records.size(), ms);
      std::fflush(stderr);
    }
  }
  if (tty) std::fprintf(stderr, "\n");
  const bool slash = !job.output.empty() && job.output.back() == '/';
  std::printf("%s: %zu frame%s written to %s%s", job.input.c_str(), written,
              written == 1 ? "" : "s", job.output.c_str(), slash ? "" : "/");
  if (damaged) std::printf(", %zu damaged or undecodable", damaged);
  std::printf("\n");
  *exit_code = damaged ? kExitFailure : kExitOk;
  return Status::Ok();
}

Status run_info_video(const std::vector<uint8_t>& file, const std::string& input, int* exit_code) {
  VideoStreamIndex index;
  IBRAC_RETURN_IF_ERROR(index_video_stream(file, &index).with_context(input));
  const VideoSequenceHeader& h = index.header;
  const auto codec = static_cast<video::Codec>(h.codec);
  std::printf("%s: ibrac video stream version %u, %dx%d, codec %s (%s), %zu records, %zu bytes\n",
              input.c_str(), kVideoStreamVersion, h.width, h.height, video::codec_name(codec),
              video::webcodecs_codec_string(codec, h.width, h.height).c_str(), index.records.size(),
              file.size());
  std::printf(
      "bounds (%g, %g, %g) .. (%g, %g, %g), background #%02x%02x%02x, depth bits %d, "
      "color BT.709 limited range\n",
      h.bounds.lo.x, h.bounds.lo.y, h.bounds.lo.z, h.bounds.hi.x, h.bounds.hi.y, h.bounds.hi.z,
      h.background.r, h.background.g, h.background.b, h.depth_bits);
  std::printf("%6s %-13s %9s %8s %10s  %s\n", "frame", "record", "bytes", "bpp", "offset",
              "camera position");
  const double pixels = static_cast<double>(h.width) * h.height;
  int damaged = static_cast<int>(index.damage.size());
  for (const Status& s : index.damage)
    std::fprintf(stderr, "ibrac: %s: %s\n", input.c_str(), s.message().c_str());
  for (const RecordSpan& r : index.records) {
    VideoRecord v;
    const Status s = parse_video_record(r.bytes, r.offset, h, &v);
    if (!s.ok()) {
      std::fprintf(stderr, "ibrac: %s: %s\n", input.c_str(), s.message().c_str());
      ++damaged;
      continue;
    }
    // A `video` record carries no camera (docs/video-stream.md 4.1).
    char camera[96] = "-";
    if (v.type != VideoRecordType::kVideo)
      std::snprintf(camera, sizeof camera, "(%.4f, %.4f, %.4f)", v.camera.position.x,
                    v.camera.position.y, v.camera.position.z);
    char scale[32] = "";
    if (v.type == VideoRecordType::kPreviewDepth)
      std::snprintf(scale, sizeof scale, "  [1/%d, %d bits dropped]", v.depth_format.scale,
                    v.depth_format.dropped_bits);
    std::printf("%6u %-13s %9zu %8.4f %10llu  %s%s%s\n", v.frame_number,
                video_record_type_name(v.type), r.bytes.size(), 8.0 * r.bytes.size() / pixels,
                static_cast<unsigned long long>(r.offset), camera, v.key ? "  [key]" : "", scale);
  }
  *exit_code = damaged ? kExitFailure : kExitOk;
  return Status::Ok();
}

}  // namespace ibrac::cli
