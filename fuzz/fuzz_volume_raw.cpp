// Fuzz target: load_raw, headerless voxels with --dims/--type/--endian (volume/volume_io.h).
//
// The last three input bytes are the options, the rest the file. Byte -1: bits 0..5 the x size
// - 1, bit 6 also builds the scene and renders a small frame (volume_check.h), bit 7 writes a
// .raw.gz as the input is (damaged gzip) instead of gzipping it. Byte -2: bits 0..5 the y size
// - 1. Byte -3: bits 0..3 the z size - 1, bits 4..5 the type (uint8, uint16, float32; 3: no
// --dims given at all), bit 6 big-endian, bit 7 a .raw.gz file instead of .raw.
#include "fileio/file_reader.h"
#include "fuzz_support.h"
#include "volume_check.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t bx = raw.take_last(), by = raw.take_last(), bz = raw.take_last();
  fuzz::Input in = raw.exact();
  RawVolumeOptions opt;
  opt.dims[0] = 1 + (bx & 63);
  opt.dims[1] = 1 + (by & 63);
  opt.dims[2] = 1 + (bz & 15);
  const int type = (bz >> 4) & 3;
  opt.given = type != 3;
  opt.type = type == 0 ? RawType::kUint8 : (type == 1 ? RawType::kUint16 : RawType::kFloat32);
  opt.big_endian = (bz & 64) != 0;
  std::string path;
  if (bz & 128) {
    path = (bx & 128) ? fuzz::write_temp_file("in.raw.gz", in.span())
                      : fuzz::write_temp_file("in.raw.gz", gzip_bytes(in.data(), in.size()));
  } else {
    path = fuzz::write_temp_file("in.raw", in.span());
  }
  fuzz::check_volume_file(path, opt, (bx & 64) != 0);
  return 0;
}
