// Fuzz target: load_nrrd, NRRD files (volume/volume_io.h). The input is the header and, for
// attached data, the payload.
//
// Last input byte: bit 0 also builds the scene and renders a small frame (volume_check.h);
// bit 1 names the file .nhdr instead of .nrrd. The bytes after the header's blank line are also
// written to "data.raw" beside it, and gzipped to "data.raw.gz", so that a header that says
// "data file: data.raw" (or data.raw.gz with encoding gzip) finds a detached payload.
#include <cstring>

#include "fileio/file_reader.h"
#include "fuzz_support.h"
#include "volume_check.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  const std::span<const uint8_t> all = in.span();
  size_t body = all.size();
  for (size_t i = 0; i + 1 < all.size(); ++i) {
    if (all[i] == '\n' && all[i + 1] == '\n') {
      body = i + 2;
      break;
    }
  }
  fuzz::write_temp_file("data.raw", all.subspan(body));
  fuzz::write_temp_file("data.raw.gz", gzip_bytes(all.data() + body, all.size() - body));
  const std::string path = fuzz::write_temp_file((options & 2) ? "in.nhdr" : "in.nrrd", all);
  fuzz::check_volume_file(path, RawVolumeOptions{}, (options & 1) != 0);
  return 0;
}
