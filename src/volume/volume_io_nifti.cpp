// NIfTI-1 and NIfTI-2 single-file volumes (.nii, .nii.gz). The loader reads and checks the
// 348-byte (NIfTI-1) or 540-byte (NIfTI-2) header itself (sizes, sample type, payload size
// against the real bytes), then asks libnifti only for what it does well: turning the
// qform/sform into an orientation. The voxels are converted here. NIfTI-2 is the same header
// with 64-bit sizes and offset and double-precision geometry, fields in another order; its
// orientation goes through libniftiio's NIfTI-1 functions in single precision, which is
// plenty to tell which axis points where (linking libnifti2 beside libniftiio would give two
// definitions of the same function names with different structs).
#include <nifti1_io.h>

#include <algorithm>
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
constexpr int kHeader2Bytes = 540;

struct NiftiHeader {
  int version = 1;
  bool swap = false;
  int64_t dims[3] = {1, 1, 1};
  int64_t volumes = 1;
  SampleType type = SampleType::kUint8;
  double spacing[3] = {1, 1, 1};
  uint64_t vox_offset = 352;
};

// The first 540 bytes (a NIfTI-2 header), or all there are if fewer; at least 348 (NIfTI-1).
StatusOr<std::vector<uint8_t>> read_head(const std::string& path, bool gz) {
  if (!gz) {
    IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
    if (size < kHeaderBytes) {
      return corrupt(path + ": file holds " + std::to_string(size) +
                     " bytes, less than the 348-byte NIfTI-1 header");
    }
    return read_file_range(path, 0, std::min<uint64_t>(size, kHeader2Bytes));
  }
  IBRAC_ASSIGN_OR_RETURN(std::vector<uint8_t> head, read_gzip_prefix(path, kHeader2Bytes));
  if (head.size() < static_cast<size_t>(kHeaderBytes)) {
    return corrupt(path + ": decompresses to " + std::to_string(head.size()) +
                   " bytes, less than the 348-byte NIfTI-1 header");
  }
  if (head.size() > static_cast<size_t>(kHeader2Bytes)) head.resize(kHeader2Bytes);
  return head;
}

StatusOr<SampleType> sample_type_of(int16_t datatype, int16_t bitpix) {
  SampleType type;
  switch (datatype) {
    case 2:
      type = SampleType::kUint8;
      break;
    case 4:
      type = SampleType::kInt16;
      break;
    case 8:
      type = SampleType::kInt32;
      break;
    case 16:
      type = SampleType::kFloat32;
      break;
    case 64:
      type = SampleType::kFloat64;
      break;
    case 256:
      type = SampleType::kInt8;
      break;
    case 512:
      type = SampleType::kUint16;
      break;
    case 768:
      type = SampleType::kUint32;
      break;
    default:
      return unsupported("datatype " + std::to_string(datatype) +
                         " is not a scalar type this loader reads");
  }
  if (bitpix != 8 * volume_internal::sample_size(type)) {
    return corrupt("bitpix " + std::to_string(bitpix) + " does not match datatype " +
                   std::to_string(datatype));
  }
  return type;
}

double usable_spacing(double p) {
  p = std::fabs(p);
  return (std::isfinite(p) && p > 1e-6 && p < 1e6) ? p : 1.0;
}

// NIfTI-2 (540 bytes): sizeof_hdr, magic "n+2\0\r\n\032\n" at 4, datatype 12, bitpix 14,
// int64 dim[8] at 16, double pixdim[8] at 104, int64 vox_offset at 168.
StatusOr<NiftiHeader> parse_header2(const std::vector<uint8_t>& h, bool swap) {
  if (h.size() < static_cast<size_t>(kHeader2Bytes))
    return corrupt("holds " + std::to_string(h.size()) +
                   " bytes, less than the 540-byte NIfTI-2 header");
  const uint8_t* magic = h.data() + 4;
  if (std::memcmp(magic, "ni2\0", 4) == 0)
    return unsupported("header/image pairs (.hdr + .img) are not supported; use a .nii file");
  if (std::memcmp(magic, "n+2\0", 4) != 0) return corrupt("bad NIfTI-2 magic (expected \"n+2\")");
  NiftiHeader out;
  out.version = 2;
  out.swap = swap;
  int64_t dim[8];
  for (int i = 0; i < 8; ++i) dim[i] = load_sample<int64_t>(h.data() + 16 + 8 * i, swap);
  if (dim[0] < 1 || dim[0] > 7)
    return corrupt("dim[0] is " + std::to_string(dim[0]) + " (must be 1 to 7)");
  for (int i = 1; i <= dim[0]; ++i) {
    // Above 2^31 no volume of ours fits anyway (check_dims); refusing here keeps products small.
    if (dim[i] < 1 || dim[i] > (int64_t{1} << 31))
      return corrupt("dim[" + std::to_string(i) + "] is " + std::to_string(dim[i]) +
                     " (sizes must be 1 to 2^31)");
  }
  for (int i = 0; i < 3; ++i) out.dims[i] = i + 1 <= dim[0] ? dim[i + 1] : 1;
  // The count of volumes is only reported ("first of N volumes"); it saturates at 2^40, tested
  // before the product is formed (each dim[i] is at most 2^31, so four of them overflow).
  constexpr int64_t kMaxVolumes = int64_t{1} << 40;
  for (int i = 4; i <= dim[0]; ++i)
    out.volumes = out.volumes > kMaxVolumes / dim[i] ? kMaxVolumes : out.volumes * dim[i];
  IBRAC_RETURN_IF_ERROR(volume_internal::check_dims(out.dims));
  IBRAC_ASSIGN_OR_RETURN(out.type, sample_type_of(load_sample<int16_t>(h.data() + 12, swap),
                                                  load_sample<int16_t>(h.data() + 14, swap)));
  for (int i = 0; i < 3; ++i)
    out.spacing[i] = usable_spacing(load_sample<double>(h.data() + 104 + 8 * (i + 1), swap));
  const int64_t off = load_sample<int64_t>(h.data() + 168, swap);
  if (off < kHeader2Bytes || off > int64_t{1000000000000})
    return corrupt("vox_offset " + std::to_string(off) + " is not a valid byte offset");
  out.vox_offset = static_cast<uint64_t>(off);
  return out;
}

// Checks every field the payload size depends on; the message says what was wrong.
StatusOr<NiftiHeader> parse_header(const std::vector<uint8_t>& h) {
  NiftiHeader out;
  const int32_t le = load_sample<int32_t>(h.data(), false);
  const int32_t be = load_sample<int32_t>(h.data(), true);
  if (le == kHeader2Bytes) return parse_header2(h, false);
  if (be == kHeader2Bytes) return parse_header2(h, true);
  if (le == kHeaderBytes) {
    out.swap = false;
  } else if (be == kHeaderBytes) {
    out.swap = true;
  } else {
    return corrupt("not a NIfTI file (sizeof_hdr is " + std::to_string(le) +
                   ", expected 348 or 540)");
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
  IBRAC_ASSIGN_OR_RETURN(out.type, sample_type_of(load_sample<int16_t>(h.data() + 70, swap),
                                                  load_sample<int16_t>(h.data() + 72, swap)));
  for (int i = 0; i < 3; ++i)
    out.spacing[i] = load_sample<float>(h.data() + 76 + 4 * (i + 1), swap);
  for (double& p : out.spacing) p = usable_spacing(p);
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

// Where the volume's axes point and where its voxels lie, from the header's transform.
struct NiftiGeometry {
  VolumeOrientation orientation;
  IndexToPhysical physical;
};

// The header's scl_slope and scl_inter (NIfTI-1: floats at 112 and 116; NIfTI-2: doubles at 176
// and 184). A slope of 0 (or one that is not finite) means no scaling, as the standard says.
void read_scaling(const std::vector<uint8_t>& h, int version, bool swap, FileValueMap* map) {
  const double slope = version == 2 ? load_sample<double>(h.data() + 176, swap)
                                    : load_sample<float>(h.data() + 112, swap);
  const double inter = version == 2 ? load_sample<double>(h.data() + 184, swap)
                                    : load_sample<float>(h.data() + 116, swap);
  if (slope == 0 || !std::isfinite(slope)) return;
  map->slope = slope;
  map->inter = std::isfinite(inter) ? inter : 0.0;
}

IndexToPhysical physical_of(const mat44& m, const double spacing[3]) {
  IndexToPhysical t;
  t.space = "RAS";
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) {
      t.m[r][c] = m.m[r][c];
      if (!std::isfinite(t.m[r][c])) {
        IndexToPhysical d = IndexToPhysical::diagonal(Vec3(spacing[0], spacing[1], spacing[2]));
        d.space = "RAS";
        return d;
      }
    }
  }
  return t;
}

void orientation_codes(const mat44& m, int ras[3]) {
  int codes[3] = {0, 0, 0};
  nifti_mat44_to_orientation(m, &codes[0], &codes[1], &codes[2]);
  for (int i = 0; i < 3; ++i) ras[i] = signed_ras(codes[i]);
}

// From the header bytes already read and checked, not the file: libnifti would open the file
// by the name's extension, which need not say NIfTI (fileio/file_format.h).
StatusOr<NiftiGeometry> nifti_geometry(const std::string& path, const std::vector<uint8_t>& head,
                                       const double spacing[3]) {
  std::lock_guard<std::mutex> lock(nifti_mutex());
  nifti_set_debug_level(0);
  nifti_1_header header;
  if (head.size() < sizeof header) return corrupt(path + ": the NIfTI header is cut short");
  std::memcpy(&header, head.data(), sizeof header);
  nifti_image* nim = nifti_convert_nhdr2nim(header, path.c_str());
  if (!nim) return corrupt(path + ": libnifti could not read the header");
  const mat44 m = nim->sform_code > 0 ? nim->sto_xyz : nim->qto_xyz;
  nifti_image_free(nim);
  int ras[3];
  orientation_codes(m, ras);
  return NiftiGeometry{orientation_from_ras(ras), physical_of(m, spacing)};
}

// The same for a NIfTI-2 header, as libnifti does for NIfTI-1: the sform if its code says
// so, else the qform's quaternion, else the voxel sizes on the diagonal (method 1).
StatusOr<NiftiGeometry> nifti2_geometry(const std::vector<uint8_t>& h, bool swap,
                                        const double spacing[3]) {
  auto d = [&](int offset) {
    return static_cast<float>(load_sample<double>(h.data() + offset, swap));
  };
  const int32_t qform_code = load_sample<int32_t>(h.data() + 344, swap);
  const int32_t sform_code = load_sample<int32_t>(h.data() + 348, swap);
  std::lock_guard<std::mutex> lock(nifti_mutex());
  mat44 m;
  if (sform_code > 0) {
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) m.m[r][c] = d(400 + 32 * r + 8 * c);
    m.m[3][0] = m.m[3][1] = m.m[3][2] = 0;
    m.m[3][3] = 1;
  } else if (qform_code > 0) {
    const float qfac = d(104) < 0 ? -1.0f : 1.0f;  // pixdim[0]
    m = nifti_quatern_to_mat44(d(352), d(360), d(368), d(376), d(384), d(392), d(112), d(120),
                               d(128), qfac);
  } else {
    m = nifti_quatern_to_mat44(0, 0, 0, 0, 0, 0, d(112), d(120), d(128), 1);
  }
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c)
      if (!std::isfinite(m.m[r][c])) m = nifti_quatern_to_mat44(0, 0, 0, 0, 0, 0, 1, 1, 1, 1);
  int ras[3];
  orientation_codes(m, ras);
  return NiftiGeometry{orientation_from_ras(ras), physical_of(m, spacing)};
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
  IBRAC_ASSIGN_OR_RETURN(const NiftiGeometry geometry,
                         hd.version == 2 ? nifti2_geometry(head, hd.swap, hd.spacing)
                                         : nifti_geometry(path, head, hd.spacing));
  VolumeData out;
  for (int i = 0; i < 3; ++i) out.grid.dims[i] = static_cast<int>(hd.dims[i]);
  out.grid.spacing = Vec3(hd.spacing[0], hd.spacing[1], hd.spacing[2]);
  out.grid.values =
      volume_internal::normalize_samples(payload.data(), n, hd.type, hd.swap, &out.file_values);
  read_scaling(head, hd.version, hd.swap, &out.file_values);
  out.orientation = geometry.orientation;
  out.physical = geometry.physical;
  out.format = hd.version == 2 ? "nifti-2" : "nifti";
  if (hd.volumes > 1) out.format += ", first of " + std::to_string(hd.volumes) + " volumes";
  out.sample_type = volume_internal::sample_type_name(hd.type);
  return out;
}

}  // namespace ibrac
