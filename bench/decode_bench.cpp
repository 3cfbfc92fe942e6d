// ibrac_decode_bench: the decoder alone on a .ibrac stream (issue 10: where a P-frame's decode
// goes besides R_I). Decodes every frame of the stream `--rounds` times with a fresh Decoder each
// round and prints the median decode time of the I- and P-frames. No PNG, no hashing, so that
// `perf record` or callgrind on this binary see the decoder only.
//
//   ibrac_decode_bench STREAM [--rounds N] [--threads T] [--plain-threads]
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "decoder/bitstream.h"
#include "decoder/decoder.h"
#include "decoder/row_pool.h"

namespace {

using namespace ibrac;
using Clock = std::chrono::steady_clock;

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"The decoder alone on a .ibrac stream: median decode ms of its I- and P-frames."};
  std::string input;
  int rounds = 3, threads = 1;
  bool plain_threads = false;
  app.add_option("stream", input, "The .ibrac stream")->required();
  app.add_option("--rounds", rounds, "Times the whole stream is decoded")
      ->check(CLI::Range(1, 1000));
  app.add_option("--threads", threads, "R_I threads (0: all cores)")->check(CLI::Range(0, 256));
  app.add_flag("--plain-threads", plain_threads,
               "Start and join R_I's threads in every pass instead of keeping them for the "
               "stream, as `ibrac decode` does (to compare)");
  CLI11_PARSE(app, argc, argv);

  std::ifstream in(input, std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "ibrac_decode_bench: %s: cannot open\n", input.c_str());
    return 1;
  }
  const std::vector<uint8_t> file{std::istreambuf_iterator<char>(in), {}};
  StreamIndex index;
  if (Status s = index_stream(file, &index); !s.ok()) {
    std::fprintf(stderr, "ibrac_decode_bench: %s: %s\n", input.c_str(), s.message().c_str());
    return 1;
  }
  std::vector<double> intra, predicted;
  for (int round = 0; round < rounds; ++round) {
    const std::unique_ptr<RowPool> pool = plain_threads ? nullptr : make_decode_pool(threads);
    DecoderOptions options{threads};
    if (pool) options.runner = pool->runner();
    Decoder decoder(options);
    if (Status s = decoder.set_sequence_header(file); !s.ok()) {
      std::fprintf(stderr, "ibrac_decode_bench: %s: %s\n", input.c_str(), s.message().c_str());
      return 1;
    }
    DecodedFrame frame;
    for (const RecordSpan& r : index.frames) {
      const auto t0 = Clock::now();
      const Status s = decoder.decode_frame(r.bytes, r.offset, &frame);
      const double ms = ms_since(t0);
      if (!s.ok()) {
        std::fprintf(stderr, "ibrac_decode_bench: %s: %s\n", input.c_str(), s.message().c_str());
        return 1;
      }
      (frame.type == FrameType::kIntra ? intra : predicted).push_back(ms);
    }
  }
  std::printf("%s: %zu frames x %d rounds, threads %d\n", input.c_str(), index.frames.size(),
              rounds, threads);
  std::printf("I-frames: median %.2f ms (%zu)\n", median(intra), intra.size());
  std::printf("P-frames: median %.2f ms (%zu)\n", median(predicted), predicted.size());
  return 0;
}
