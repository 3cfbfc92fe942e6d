// Fuzz target: the decoder on a whole .ibrac stream (Decoder::set_sequence_header, then
// decode_frame on every record), as `ibrac decode` and the web client run it. The main target.
//
// The decoder is capped at 256 x 256 pixels so that no input makes it hold more than a few MiB.
// Last input byte: bit 0 repairs every CRC first (so that mutations reach the range decoder and
// R_I); bit 1 splits the file with index_stream (damage recovery) instead of walking size fields;
// bit 2 decodes a second time with 3 threads and requires bit-identical frames (rows split
// differently must not change a pixel); bit 3 asks for a preview from each frame's camera.
#include <vector>

#include "decoder/bitstream.h"
#include "decoder/decoder.h"
#include "fuzz_support.h"
#include "stream_repair.h"

using namespace ibrac;

namespace {

constexpr uint64_t kMaxPixels = 256 * 256;

// The records in file order: by size fields alone, stopping at the first that does not fit.
std::vector<RecordSpan> walk_records(std::span<const uint8_t> file) {
  std::vector<RecordSpan> out;
  size_t pos = kSequenceHeaderSize;
  while (pos + 4 <= file.size()) {
    const uint64_t n = uint64_t{fuzz::get_u32(file.data() + pos)} + 4;
    if (n > file.size() - pos) break;
    out.push_back({pos, file.subspan(pos, static_cast<size_t>(n))});
    pos += static_cast<size_t>(n);
  }
  return out;
}

struct Result {
  Status status;
  DecodedFrame frame;
};

std::vector<Result> decode_all(std::span<const uint8_t> file,
                               const std::vector<RecordSpan>& records, int threads, bool preview) {
  std::vector<Result> results;
  Decoder decoder(DecoderOptions{threads, kMaxPixels});
  const Status hs = decoder.set_sequence_header(file);
  fuzz::expect_one_line(hs);
  if (!hs.ok()) return results;
  const SequenceHeader& seq = decoder.header();
  for (const RecordSpan& r : records) {
    Result res;
    res.status = decoder.decode_frame(r.bytes, r.offset, &res.frame);
    fuzz::expect_one_line(res.status);
    if (res.status.ok()) {
      const ColorImage& c = res.frame.color;
      IBRAC_FUZZ_EXPECT(c.width == seq.width && c.height == seq.height &&
                            c.pixels.size() == static_cast<size_t>(seq.width) * seq.height,
                        "decoded frame has the wrong size");
      IBRAC_FUZZ_EXPECT(res.frame.residual_pixels <= c.pixels.size(), "more residual than pixels");
    }
    if (preview && res.status.ok()) {
      ColorImage p;
      const Status ps = decoder.preview(res.frame.camera, &p);
      fuzz::expect_one_line(ps);
      if (ps.ok())
        IBRAC_FUZZ_EXPECT(p.pixels.size() == static_cast<size_t>(seq.width) * seq.height,
                          "preview has the wrong size");
    }
    results.push_back(std::move(res));
  }
  return results;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  if (options & 1) fuzz::repair_stream(in.mutable_data(), in.size());

  std::vector<RecordSpan> records;
  if (options & 2) {
    StreamIndex index;
    const Status s = index_stream(in.span(), &index);
    fuzz::expect_one_line(s);
    if (!s.ok()) return 0;
    records = index.frames;
  } else {
    records = walk_records(in.span());
  }
  const bool preview = (options & 8) != 0;
  const std::vector<Result> one = decode_all(in.span(), records, 1, preview);
  if (options & 4) {
    const std::vector<Result> three = decode_all(in.span(), records, 3, false);
    IBRAC_FUZZ_EXPECT(one.size() == three.size(), "thread count changed what was decoded");
    for (size_t i = 0; i < one.size(); ++i) {
      IBRAC_FUZZ_EXPECT(one[i].status.code() == three[i].status.code() &&
                            one[i].status.message() == three[i].status.message(),
                        "frame %zu: thread count changed the status", i);
      if (!one[i].status.ok()) continue;
      IBRAC_FUZZ_EXPECT(one[i].frame.color.pixels == three[i].frame.color.pixels &&
                            one[i].frame.residual_pixels == three[i].frame.residual_pixels,
                        "frame %zu: thread count changed the pixels", i);
    }
  }
  return 0;
}
