// NIfTI-1 single-file volumes (.nii, .nii.gz). The loader reads and checks the 348-byte header
// itself (sizes, sample type, payload size against the real bytes), then asks libnifti only
// for what it does well: the qform/sform orientation. The voxels are converted here.
#include <nifti1_io.h>

#include <cmath>
#include <cstring>
#include <mutex>
#include <vector>

#include "fileio/file_reader.h"
#include "volume/volume_io.h"
#include "volume/volume_io_util.h"

namespace ibrac {

using volume_internal::load_sample;
using volume_internal::SampleType;

namespace {

constexpr int kHeaderBytes = 348;

struct NiftiHeader {
  bool swap = false;
  int64_t dims[3] = {1, 1, 1};
  int64_t volumes = 1;
  SampleType type = SampleType::kUint8;
  double spacing[3] = {1, 1, 1};
  uint64_t vox_offset = 352;
};

StatusOr<std::vector<uint8_t>> read_head(const std::string& path, bool gz) {
  if (!gz) {
    IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
    if (size < kHeaderBytes) {
      return corrupt(path + ": file holds " + std::to_string(size) +
                     " bytes, less than the 348-byte NIfTI-1 header");
    }
    return read_file_range(path, 0, kHeaderBytes);
  }
  IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> head, read_gzip_prefix(path, kHeaderBytes));
  if (head.size() < static_cast<size_t>(kHeaderBytes)) {
    return corrupt(path + ": decompresses to " + std::to_string(head.size()) +
                   " bytes, less than the 348-byte NIfTI-1 header");
  }
  head.resize(kHeaderBytes);
  return head;
}

// Checks every field the payload size depends on; the message says what was wrong.
StatusOr<NiftiHeader> parse_header(const std::vector<uint8_t>& h) {
  NiftiHeader out;
  const int32_t le = load_sample<int32_t>(h.data(), false);
  const int32_t be = load_sample<int32_t>(h.data(), true);
  if (le == 540 || be == 540) return unsupported("NIfTI-2 files are not supported (NIfTI-1 only)");
  if (le == kHeaderBytes) {
    out.swap = false;
  } else if (be == kHeaderBytes) {
    out.swap = true;
  } else {
    return corrupt("not a NIfTI-1 file (sizeof_hdr is " + std::to_string(le) + ", expected 348)");
  }
  const uint8_t* magic = h.data() + 344;
  if (std::memcmp(magic, "ni1\0", 4) == 0) {
    return unsupported("header/image pairs (.hdr + .img) are not supported; use a .nii file");
  }
  if (std::memcmp(magic, "n+1\0", 4) != 0) return corrupt("bad NIfTI-1 magic (expected \"n+1\")");
  const bool swap = out.swap;
  int16_t dim[8];
  for (int i = 0; i < 8; ++i) dim[i] = load_sample<int16_t>(h.data() + 40 + 2 * i, swap);
  if (dim[0] < 1 || dim[0] > 7) {
    return corrupt("dim[0] is " + std::to_string(dim[0]) + " (must be 1 to 7)");
  }
  for (int i = 1; i <= dim[0]; ++i) {
    if (dim[i] < 1) {
      return corrupt("dim[" + std::to_string(i) + "] is " + std::to_string(dim[i]) +
                     " (sizes must be >= 1)");
    }
  }
  for (int i = 0; i < 3; ++i) out.dims[i] = i + 1 <= dim[0] ? dim[i + 1] : 1;
  for (int i = 4; i <= dim[0]; ++i) out.volumes *= dim[i];
  IBRAC_RETURN_IF_ERROR(volume_internal::check_dims(out.dims));
  const int16_t datatype = load_sample<int16_t>(h.data() + 70, swap);
  const int16_t bitpix = load_sample<int16_t>(h.data() + 72, swap);
  switch (datatype) {
    case 2:
      out.type = SampleType::kUint8;
      break;
    case 4:
      out.type = SampleType::kInt16;
      break;
    case 8:
      out.type = SampleType::kInt32;
      break;
    case 16:
      out.type = SampleType::kFloat32;
      break;
    case 64:
      out.type = SampleType::kFloat64;
      break;
    case 256:
      out.type = SampleType::kInt8;
      break;
    case 512:
      out.type = SampleType::kUint16;
      break;
    case 768:
      out.type = SampleType::kUint32;
      break;
    default:
      return unsupported("datatype " + std::to_string(datatype) +
                         " is not a scalar type this loader reads");
  }
  if (bitpix != 8 * volume_internal::sample_size(out.type)) {
    return corrupt("bitpix " + std::to_string(bitpix) + " does not match datatype " +
                   std::to_string(datatype));
  }
  for (int i = 0; i < 3; ++i) {
    const double p =
        std::fabs(static_cast<double>(load_sample<float>(h.data() + 76 + 4 * (i + 1), swap)));
    out.spacing[i] = (std::isfinite(p) && p > 1e-6 && p < 1e6) ? p : 1.0;
  }
  const double off = load_sample<float>(h.data() + 108, swap);
  if (!std::isfinite(off) || off < kHeaderBytes || off > 1e12) {
    return corrupt("vox_offset " + std::to_string(off) + " is not a valid byte offset");
  }
  out.vox_offset = static_cast<uint64_t>(off);
  return out;
}

int signed_ras(int code) {
  switch (code) {
    case NIFTI_L2R:
      return 1;
    case NIFTI_R2L:
      return -1;
    case NIFTI_P2A:
      return 2;
    case NIFTI_A2P:
      return -2;
    case NIFTI_I2S:
      return 3;
    case NIFTI_S2I:
      return -3;
    default:
      return 0;
  }
}

// libnifti keeps global options and prints with fprintf: one caller at a time, quietly.
std::mutex& nifti_mutex() {
  static std::mutex m;
  return m;
}

// From the header bytes already read and checked, not the file: libnifti would open the file
// by the name's extension, which need not say NIfTI (fileio/file_format.h).
StatusOr<VolumeOrientation> nifti_orientation(const std::string& path,
                                              const std::vector<uint8_t>& head) {
  std::lock_guard<std::mutex> lock(nifti_mutex());
  nifti_set_debug_level(0);
  nifti_1_header header;
  if (head.size() < sizeof header) return corrupt(path + ": the NIfTI header is cut short");
  std::memcpy(&header, head.data(), sizeof header);
  nifti_image* nim = nifti_convert_nhdr2nim(header, path.c_str());
  if (!nim) return corrupt(path + ": libnifti could not read the header");
  const mat44& m = nim->sform_code > 0 ? nim->sto_xyz : nim->qto_xyz;
  int codes[3] = {0, 0, 0};
  nifti_mat44_to_orientation(m, &codes[0], &codes[1], &codes[2]);
  nifti_image_free(nim);
  int ras[3];
  for (int i = 0; i < 3; ++i) ras[i] = signed_ras(codes[i]);
  return orientation_from_ras(ras);
}

}  // namespace

StatusOr<VolumeData> load_nifti(const std::string& path) {
  return load_nifti(path, volume_internal::ends_with_ci(path, ".gz"));
}

StatusOr<VolumeData> load_nifti(const std::string& path, bool gz) {
  IBRAC_ASSIGN_OR_RETURN(const std::vector<uint8_t> head, read_head(path, gz));
  StatusOr<NiftiHeader> parsed = parse_header(head);
  if (!parsed.ok()) return parsed.status().with_context(path);
  const NiftiHeader& hd = *parsed;
  const int64_t n = hd.dims[0] * hd.dims[1] * hd.dims[2];
  const uint64_t bytes_needed = static_cast<uint64_t>(n) * volume_internal::sample_size(hd.type);
  const uint64_t need = hd.vox_offset + bytes_needed;
  const std::string claim = "header claims " + volume_internal::payload_text(hd.dims, hd.type) +
                            " at offset " + std::to_string(hd.vox_offset);
  std::vector<uint8_t> payload;
  if (gz) {
    IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> all, read_gzip_prefix(path, need));
    if (all.size() < need) {
      return corrupt(path + ": " + claim + " but the file decompresses to " +
                     std::to_string(all.size()) + " bytes");
    }
    payload.assign(all.begin() + static_cast<std::ptrdiff_t>(hd.vox_offset),
                   all.begin() + static_cast<std::ptrdiff_t>(need));
  } else {
    IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
    if (size < need) {
      return corrupt(path + ": " + claim + " but the file holds " + std::to_string(size) +
                     " bytes");
    }
    IBRAC_ASSIGN_OR_RETURN(payload, read_file_range(path, hd.vox_offset, bytes_needed));
  }
  IBRAC_ASSIGN_OR_RETURN(const VolumeOrientation orientation, nifti_orientation(path, head));
  VolumeData out;
  for (int i = 0; i < 3; ++i) out.grid.dims[i] = static_cast<int>(hd.dims[i]);
  out.grid.spacing = Vec3(hd.spacing[0], hd.spacing[1], hd.spacing[2]);
  out.grid.values = volume_internal::normalize_samples(payload.data(), n, hd.type, hd.swap);
  out.orientation = orientation;
  out.format =
      hd.volumes > 1 ? "nifti, first of " + std::to_string(hd.volumes) + " volumes" : "nifti";
  out.sample_type = volume_internal::sample_type_name(hd.type);
  return out;
}

}  // namespace ibrac
