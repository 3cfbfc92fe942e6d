// Format dispatch, the VolPack .den loader and the raw loader. NIfTI and NRRD live in
// volume_io_nifti.cpp and volume_io_nrrd.cpp.
#include "volume/volume_io.h"

#include <bit>
#include <cstring>
#include <utility>

#include "fileio/file_reader.h"
#include "volume/volume_io_util.h"

namespace ibrac {

using volume_internal::check_dims;
using volume_internal::dims_string;
using volume_internal::ends_with_ci;
using volume_internal::normalize_samples;
using volume_internal::SampleType;

VolumeFormat volume_format_from_path(const std::string& path) {
  if (ends_with_ci(path, ".den")) return VolumeFormat::kDen;
  if (ends_with_ci(path, ".nii") || ends_with_ci(path, ".nii.gz")) return VolumeFormat::kNifti;
  if (ends_with_ci(path, ".nrrd") || ends_with_ci(path, ".nhdr")) return VolumeFormat::kNrrd;
  if (ends_with_ci(path, ".raw") || ends_with_ci(path, ".raw.gz")) return VolumeFormat::kRaw;
  return VolumeFormat::kUnknown;
}

StatusOr<VolumeData> load_volume_file(const std::string& path, const RawVolumeOptions& raw) {
  IBRAC_RETURN_IF_ERROR(regular_file_size(path).status());
  switch (volume_format_from_path(path)) {
    case VolumeFormat::kDen:
      return load_den(path);
    case VolumeFormat::kNifti:
      return load_nifti(path);
    case VolumeFormat::kNrrd:
      return load_nrrd(path);
    case VolumeFormat::kRaw:
      return load_raw(path, raw);
    case VolumeFormat::kUnknown:
      break;
  }
  if (raw.given) return load_raw(path, raw);
  return unsupported(path +
                     ": unknown volume format (expected .den, .nii, .nii.gz, .nrrd, .nhdr, "
                     ".raw or .raw.gz, or raw voxels with their dims given)");
}

StatusOr<VolumeData> load_volume_file_as(const std::string& path, const SniffedFile& as) {
  switch (as.format) {
    case FileFormat::kNifti1:
    case FileFormat::kNifti2:
      return load_nifti(path, as.gzipped);
    case FileFormat::kNrrd:
      if (!as.gzipped) return load_nrrd(path);
      break;
    case FileFormat::kDen:
      if (!as.gzipped) return load_den(path);
      break;
    default:
      break;
  }
  return unsupported(path + ": holds " + describe(as) + ", which is not a volume format read " +
                     (as.gzipped && is_volume_format(as.format) ? "gzipped" : "here"));
}

VolumeOrientation orientation_from_ras(const int signed_ras_axis[3]) {
  // World axis w shows the anatomical axis world_ras[w] (1 = R, 2 = A, 3 = S) in direction
  // world_sign[w]: +x = left (-R), +y = superior, +z = anterior. That is a rotation of RAS
  // (x = -R, z = A, y = S has determinant +1), so no data set is ever shown mirrored.
  static constexpr int world_ras[3] = {1, 3, 2};
  static constexpr int world_sign[3] = {-1, 1, 1};
  VolumeOrientation o;
  bool used[3] = {false, false, false};
  for (int w = 0; w < 3; ++w) {
    int found = -1;
    for (int a = 0; a < 3; ++a) {
      const int s = signed_ras_axis[a];
      if ((s == world_ras[w] || s == -world_ras[w]) && !used[a]) found = a;
    }
    if (found < 0) return VolumeOrientation{};  // degenerate: show the index axes as they are
    used[found] = true;
    o.axis[w] = found;
    const int sign = signed_ras_axis[found] > 0 ? 1 : -1;
    o.flip[w] = sign != world_sign[w];
  }
  return o;
}

namespace {

constexpr uint64_t kDenHeaderBytes = 62;

int16_t get_i16(const uint8_t* p, bool big) {
  const uint16_t v =
      big ? static_cast<uint16_t>((p[0] << 8) | p[1]) : static_cast<uint16_t>(p[0] | (p[1] << 8));
  return static_cast<int16_t>(v);
}

int32_t get_i32(const uint8_t* p, bool big) {
  const uint32_t v =
      big ? (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]}
          : uint32_t{p[0]} | (uint32_t{p[1]} << 8) | (uint32_t{p[2]} << 16) |
                (uint32_t{p[3]} << 24);
  return static_cast<int32_t>(v);
}

// .den files carry no orientation. brainsmall.den, the one .den data set in circulation,
// holds sagittal slices: volume x runs from the face to the back of the head (anterior to
// posterior), y from the top of the head down (superior to inferior) and z across (taken to be
// towards the patient's right, which makes the index frame right-handed; nothing in the file
// says otherwise). docs/volumes.md shows how this was read off the slices.
VolumeOrientation den_orientation() {
  const int ras[3] = {-2, -3, 1};
  return orientation_from_ras(ras);
}

}  // namespace

StatusOr<VolumeData> load_den(const std::string& path) {
  IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
  if (size < kDenHeaderBytes) {
    return corrupt(path + ": file holds " + std::to_string(size) +
                   " bytes, less than the 62-byte .den header");
  }
  IBRAC_ASSIGN_OR_RETURN(const std::vector<uint8_t> head,
                         read_file_range(path, 0, kDenHeaderBytes));
  // VolPack writes the header in the writer's byte order; version 1 tells which it is.
  bool big = false;
  const int16_t version = get_i16(head.data(), false);
  if (version == 0x0100) {
    big = true;
  } else if (version != 1) {
    return corrupt(path + ": not a VolPack .den file (version field is " + std::to_string(version) +
                   ", expected 1)");
  }
  // After the version: nine int16[3] arrays (orig_min, orig_max, orig_len, extr_min,
  // extr_max, extr_len, map_min, map_max, map_len), int16 map_warps, int32 map_length.
  int64_t map_len[3];
  for (int i = 0; i < 3; ++i) map_len[i] = get_i16(head.data() + 2 + 2 * (24 + i), big);
  const int64_t map_length = get_i32(head.data() + 58, big);
  const Status dims_ok = check_dims(map_len);
  if (!dims_ok.ok()) return dims_ok.with_context(path);
  const int64_t n = map_len[0] * map_len[1] * map_len[2];
  if (map_length != n) {
    return corrupt(path + ": header is inconsistent: map_len " + dims_string(map_len) + " = " +
                   std::to_string(n) + " voxels but map_length is " + std::to_string(map_length));
  }
  const uint64_t payload = size - kDenHeaderBytes;
  if (payload != static_cast<uint64_t>(n)) {
    return corrupt(path + ": header claims " + dims_string(map_len) + " = " + std::to_string(n) +
                   " voxels but the file holds " + std::to_string(payload) +
                   " bytes after the header");
  }
  IBRAC_ASSIGN_OR_RETURN(const std::vector<uint8_t> bytes,
                         read_file_range(path, kDenHeaderBytes, payload));
  VolumeData out;
  for (int i = 0; i < 3; ++i) out.grid.dims[i] = static_cast<int>(map_len[i]);
  // .den has no voxel size; VolPack renders its voxels as cubes, and so does ibrac. (The
  // header's extr_len / map_len ratio would give brainsmall.den voxels of 2 x 2 x 1.3, a head
  // only 0.65 as broad as long; cubes give 0.93, within the human range. docs/volumes.md.)
  out.grid.values = normalize_samples(bytes.data(), n, SampleType::kUint8, false, &out.file_values);
  out.physical = IndexToPhysical::diagonal(out.grid.spacing);
  out.orientation = den_orientation();
  out.format = "den";
  out.sample_type = "uint8";
  return out;
}

StatusOr<VolumeData> load_raw(const std::string& path, const RawVolumeOptions& raw) {
  // The messages name the fields of RawVolumeOptions; the CLI adds its flags (--dims, --type,
  // --big-endian) where it maps them.
  if (!raw.given) {
    return invalid_argument(path +
                            ": raw volume: dims not given (a raw file holds voxels only: its "
                            "dims, sample type and byte order must be given)");
  }
  const int64_t dims[3] = {raw.dims[0], raw.dims[1], raw.dims[2]};
  IBRAC_RETURN_IF_ERROR(check_dims(dims, "raw volume: dims").with_context(path));
  SampleType type = SampleType::kUint8;
  switch (raw.type) {
    case RawType::kUint8:
      type = SampleType::kUint8;
      break;
    case RawType::kUint16:
      type = SampleType::kUint16;
      break;
    case RawType::kFloat32:
      type = SampleType::kFloat32;
      break;
  }
  const int64_t n = dims[0] * dims[1] * dims[2];
  const uint64_t need = static_cast<uint64_t>(n) * volume_internal::sample_size(type);
  // "raw volume: 4x3x2 uint16 needs 48 bytes but the file holds 47"
  const std::string claim = "raw volume: " + dims_string(dims) + " " +
                            volume_internal::sample_type_name(type) + " needs " +
                            std::to_string(need) + " bytes but ";
  std::vector<uint8_t> bytes;
  if (ends_with_ci(path, ".gz")) {
    IBRAC_ASSIGN_OR_RETURN(bytes, read_gzip_prefix(path, need));
    if (bytes.size() != need) {
      return corrupt(path + ": " + claim + "the file decompresses to " +
                     (bytes.size() > need ? "more" : std::to_string(bytes.size())));
    }
  } else {
    IBRAC_ASSIGN_OR_RETURN(const uint64_t size, regular_file_size(path));
    if (size != need) {
      return corrupt(path + ": " + claim + "the file holds " + std::to_string(size));
    }
    IBRAC_ASSIGN_OR_RETURN(bytes, read_file_range(path, 0, need));
  }
  const bool host_big = std::endian::native == std::endian::big;
  VolumeData out;
  for (int i = 0; i < 3; ++i) out.grid.dims[i] = raw.dims[i];
  out.grid.values =
      normalize_samples(bytes.data(), n, type, raw.big_endian != host_big, &out.file_values);
  out.physical = IndexToPhysical::diagonal(out.grid.spacing);
  out.format = "raw";
  out.sample_type = volume_internal::sample_type_name(type);
  return out;
}

}  // namespace ibrac
