// The `ibrac` program behind the video benchmark's interface: `ibrac encode` writes the stream a
// user would write (any --transport), `ibrac decode` turns it into the PNGs a user would get,
// and the harness judges those. Nothing of the stream is taken on trust from the encoder: its
// size is the file's, its frames are the decoder's.
#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "decoder/video_stream.h"
#include "imageio/png.h"
#include "video_codec.h"

namespace ibrac::video {
namespace {

using Clock = std::chrono::steady_clock;

std::string quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += (c == '\'') ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  return last.empty() ? "(no message)" : last;
}

Status run_command(const std::string& cmd, const std::string& what, const std::string& log) {
  const int rc = std::system((cmd + " >>" + quote(log) + " 2>&1").c_str());
  if (rc == 0) return Status::Ok();
  return io_error(what + " failed (status " + std::to_string(rc) + "): " + last_line(log));
}

StatusOr<std::vector<nlohmann::json>> read_jsonl(const std::string& path) {
  std::ifstream in(path);
  if (!in) return io_error(path + ": cannot open");
  std::vector<nlohmann::json> rows;
  std::string line;
  for (int n = 1; std::getline(in, line); ++n) {
    if (line.empty()) continue;
    auto j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() || !j.is_object())
      return corrupt(path + ":" + std::to_string(n) + ": not a JSON object");
    rows.push_back(std::move(j));
  }
  return rows;
}

double number(const nlohmann::json& j, const char* key, double fallback = 0) {
  auto it = j.find(key);
  return it != j.end() && it->is_number() ? it->get<double>() : fallback;
}

uint32_t le32(const std::vector<uint8_t>& b, size_t at) {
  return b[at] | (b[at + 1] << 8) | (b[at + 2] << 16) | (static_cast<uint32_t>(b[at + 3]) << 24);
}

// A video stream (docs/video-stream.md 3): framing is every record byte outside its payload
// (kind, flags, LEB128 fields, the cameras of preview depth and exact records, CRC).
Status count_video_framing(const std::string& file, const std::vector<uint8_t>& b,
                           CodingReport* rep) {
  VideoStreamIndex index;
  IBRAC_RETURN_IF_ERROR(index_video_stream(b, &index).with_context(file));
  if (!index.damage.empty()) return index.damage.front().with_context(file);
  rep->framing_bytes = kSequenceHeaderSize;
  rep->depth_bytes = 0;
  for (const RecordSpan& r : index.records) {
    VideoRecord v;
    IBRAC_RETURN_IF_ERROR(
        parse_video_record(r.bytes, r.offset, index.header, &v).with_context(file));
    rep->framing_bytes += r.bytes.size() - v.payload.size();
    if (v.type == VideoRecordType::kPreviewDepth) rep->depth_bytes += v.payload.size();
  }
  return Status::Ok();
}

// Walks the records of a stream (bitstream.md 3.1) and splits its bytes into framing (header,
// fixed fields, references, CRC) and preview depth.
Status count_framing(const std::string& file, CodingReport* rep) {
  std::ifstream in(file, std::ios::binary);
  std::vector<uint8_t> b((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  constexpr size_t kHeader = 80, kFixed = 120, kCrc = 4, kPreviewDepth = 4;
  if (b.size() < kHeader) return corrupt(file + ": shorter than a sequence header");
  if (is_video_stream(b)) return count_video_framing(file, b, rep);
  rep->framing_bytes = kHeader;
  rep->depth_bytes = 0;
  size_t at = kHeader;
  while (at + 8 <= b.size()) {
    const size_t n = le32(b, at);
    const size_t refs = b[at + 7];
    if (n < kFixed - 4 + kCrc || at + 4 + n > b.size())
      return corrupt(file + ": record at byte " + std::to_string(at) + " does not fit");
    const size_t framing = kFixed + 5 * refs + kCrc;
    rep->framing_bytes += framing;
    if (b[at + 4] == kPreviewDepth) rep->depth_bytes += n + 4 - framing;
    at += 4 + n;
  }
  if (at != b.size()) return corrupt(file + ": trailing bytes after the last record");
  return Status::Ok();
}

class IbracProgramCodec : public VideoCodec {
 public:
  IbracProgramCodec(IbracProgram p, std::string name, std::string setting,
                    std::vector<std::string> extra)
      : p_(std::move(p)),
        name_(std::move(name)),
        setting_(std::move(setting)),
        extra_(std::move(extra)) {}
  std::string name() const override { return name_; }
  std::string setting() const override { return setting_; }

  StatusOr<CodingReport> run(const Sequence& seq, const FrameSink& sink) override {
    std::string stem = name_ + "_" + setting_;
    for (char& c : stem)
      if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
    const std::string base = p_.work_dir + "/" + stem;
    const std::string file = base + ".ibrac", stats = base + ".jsonl",
                      dec_stats = base + ".dec.jsonl", frames_dir = base + "_frames",
                      log = base + ".log";
    std::error_code ec;
    std::filesystem::remove_all(frames_dir, ec);
    std::filesystem::remove(log, ec);

    std::string cmd = quote(p_.binary) + " encode";
    for (const std::string& a : p_.scene_args) cmd += " " + quote(a);
    for (const std::string& a : extra_) cmd += " " + quote(a);
    cmd += " -o " + quote(file) + " --stats " + quote(stats);
    IBRAC_RETURN_IF_ERROR(run_command(cmd, "ibrac encode " + setting_, log));
    IBRAC_RETURN_IF_ERROR(run_command(quote(p_.binary) + " decode " + quote(file) + " -o " +
                                          quote(frames_dir) + " --stats " + quote(dec_stats),
                                      "ibrac decode " + setting_, log));

    CodingReport rep;
    rep.total_bytes = std::filesystem::file_size(file, ec);
    if (ec) return io_error(file + ": " + ec.message());
    IBRAC_RETURN_IF_ERROR(count_framing(file, &rep));

    IBRAC_ASSIGN_OR_RETURN(auto enc_rows, read_jsonl(stats));
    if (enc_rows.size() != seq.frames.size())
      return corrupt(stats + ": " + std::to_string(enc_rows.size()) + " frames, expected " +
                     std::to_string(seq.frames.size()));
    double rendered = 0;
    for (const nlohmann::json& j : enc_rows) {
      rep.frame_bytes.push_back(static_cast<size_t>(number(j, "bytes")));
      const std::string type = j.value("type", std::string("?"));
      rep.frame_types.push_back(type.empty() ? '?' : type[0]);
      // The stream's own figure when it states one; today's stream: its I-frames are full
      // renders (residual fraction 1) and its P-frames render the residual pixels.
      rendered += number(j, "rendered_fraction", number(j, "residual_fraction"));
      // A video stream's encode_ms is IBRAC's part (R_I, R_M, its entropy coder);
      // video_encode_ms the video encoder's. The server's own decode of each packet (for the
      // frame hash) is left out, as a full-render streamer does not do it either.
      const double server_ms = number(j, "encode_ms") + number(j, "video_encode_ms");
      rep.server_seconds += server_ms / 1000.0;
      rep.encode_seconds += (server_ms - number(j, "rm_ms")) / 1000.0;
    }
    rep.rendered_fraction = rendered / static_cast<double>(enc_rows.size());

    IBRAC_ASSIGN_OR_RETURN(auto dec_rows, read_jsonl(dec_stats));
    // Today's stream states decode_ms per frame, a video stream video_decode_ms per packet (its
    // preview depth, decoded by the page for its preview only, is not timed).
    for (const nlohmann::json& j : dec_rows)
      rep.decode_seconds += (number(j, "decode_ms") + number(j, "video_decode_ms")) / 1000.0;

    for (size_t i = 0; i < seq.frames.size(); ++i) {
      char name[32];
      std::snprintf(name, sizeof name, "/frame_%04zu.png", i);
      IBRAC_ASSIGN_OR_RETURN(ColorImage img, read_png(frames_dir + name));
      IBRAC_RETURN_IF_ERROR(sink(i, img));
    }
    if (!p_.keep_files) {
      std::filesystem::remove_all(frames_dir, ec);
      std::filesystem::remove(file, ec);
    }
    return rep;
  }

 private:
  IbracProgram p_;
  std::string name_, setting_;
  std::vector<std::string> extra_;
};

}  // namespace

std::unique_ptr<VideoCodec> make_ibrac_program_codec(IbracProgram program, std::string name,
                                                     std::string setting,
                                                     std::vector<std::string> extra_args) {
  return std::make_unique<IbracProgramCodec>(std::move(program), std::move(name),
                                             std::move(setting), std::move(extra_args));
}

}  // namespace ibrac::video
