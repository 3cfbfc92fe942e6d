// 8-bit 4:2:0 pictures and the one colour conversion of the video transports: BT.709, limited
// range, integer arithmetic, exactly the formulas of docs/video-stream.md section 6. Every
// native figure (PSNR, decoded PNGs) goes through i420_to_rgb, so it is the reference.
#pragma once

#include <cstdint>
#include <vector>

#include "base/image.h"

namespace ibrac::video {

// Packed planes: y is width * height, u and v are (width + 1) / 2 * (height + 1) / 2.
struct I420Image {
  int width = 0, height = 0;
  std::vector<uint8_t> y, u, v;
  int chroma_width() const { return (width + 1) / 2; }
  int chroma_height() const { return (height + 1) / 2; }
};

// The AVX2 kernel where the CPU has it, else the scalar one: the same bytes.
void rgb_to_i420(const ColorImage& rgb, I420Image* out);
// The same planes, block by block with the edges' bounds tested everywhere: the oracle of
// rgb_to_i420's fast paths (video_test.cpp compares them byte for byte).
void rgb_to_i420_plain(const ColorImage& rgb, I420Image* out);
// The fast paths themselves: two rows at a time, each 2x2 block read once; the AVX2 one does
// 4 blocks at a time and returns false, writing nothing, on a CPU without AVX2 (or in a build
// for another architecture than x86-64).
void rgb_to_i420_scalar(const ColorImage& rgb, I420Image* out);
bool rgb_to_i420_avx2(const ColorImage& rgb, I420Image* out);
void i420_to_rgb(const I420Image& yuv, ColorImage* out);

// FNV-1a 64 (base/hash.h) over Y, then U, then V, rows packed with no stride padding: what the
// web client hashes from VideoFrame.copyTo() with a packed layout (docs/video-stream.md 7).
uint64_t i420_hash(const I420Image& image);

}  // namespace ibrac::video
