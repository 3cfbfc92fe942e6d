// Fuzz target: load_nifti, NIfTI-1 single files (volume/volume_io.h). The input is the file.
//
// Last input byte: bit 0 also builds the scene and renders a small frame (volume_check.h);
// bit 1 gzips the input and loads it as .nii.gz; bit 2 (without bit 1) writes the input as it is
// to a .nii.gz, so that the loader meets damaged gzip.
#include "fileio/file_reader.h"
#include "fuzz_support.h"
#include "volume_check.h"

using namespace ibrac;

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  fuzz::Input raw(data, size);
  const uint8_t options = raw.take_last();
  fuzz::Input in = raw.exact();
  std::string path;
  if (options & 2)
    path = fuzz::write_temp_file("in.nii.gz", gzip_bytes(in.data(), in.size()));
  else if (options & 4)
    path = fuzz::write_temp_file("in.nii.gz", in.span());
  else
    path = fuzz::write_temp_file("in.nii", in.span());
  fuzz::check_volume_file(path, RawVolumeOptions{}, (options & 1) != 0);
  return 0;
}
