// Fuzz target: load_den, VolPack .den files (volume/volume_io.h). The input is the file.
//
// Last input byte: bit 0 also builds the scene and renders a small frame (volume_check.h).
#include "fuzz_support.h"
#include "volume_check.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  const std::string path = fuzz::write_temp_file("in.den", in.span());
  fuzz::check_volume_file(path, RawVolumeOptions{}, (options & 1) != 0);
  return 0;
}
