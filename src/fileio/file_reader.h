// Bounded reads of untrusted files, plain or gzipped: the one reader behind every loader
// (volumes, meshes, transfer functions, key-frame files).
//
// What it promises:
// - Nothing a file merely claims is allocated. Plain reads take a byte count the caller has
//   checked against regular_file_size(); gzip output grows only as the stream really delivers
//   bytes, and never past the cap the caller gives.
// - No read brings more than kMaxFileReadBytes into memory, whatever cap a caller asks for.
//   Each loader passes a cap that fits what it reads (a volume: exactly the bytes its checked
//   header claims; a mesh: kMaxInflatedBytes; a transfer function: 1 MiB).
// - Every failure is one line that starts with the path and says what is wrong:
//   "brain.nii.gz: gzip stream is truncated after 1048576 bytes". The codes: not_found (no such
//   file), io_error (not a regular file, cannot open or read), corrupt (not gzip, damaged
//   gzip), limit_exceeded (more bytes than the cap).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "base/status.h"

namespace ibrac {

// 16 GiB: the largest payload any loader accepts (2^31 voxels of float64, volume_io.h).
inline constexpr uint64_t kMaxFileReadBytes = uint64_t{16} << 30;

// "16 MiB", "2 GiB", or "1000 bytes": a cap as messages print it.
std::string byte_count_text(uint64_t bytes);

// Size of a regular file: not_found "PATH: no such file", io_error "PATH: not a regular file".
StatusOr<uint64_t> regular_file_size(const std::string& path);

// Bytes [offset, offset + n) of a file; io_error when the file holds fewer (the caller checks
// the size first, so that is a file that changed under it), limit_exceeded when n is beyond
// kMaxFileReadBytes.
StatusOr<std::vector<uint8_t>> read_file_range(const std::string& path, uint64_t offset,
                                               uint64_t n);

// The whole file, which must hold at most max_bytes: limit_exceeded "PATH: the file holds N
// bytes, more than the limit of 1 MiB" otherwise.
StatusOr<std::vector<uint8_t>> read_file(const std::string& path, uint64_t max_bytes);

// The inflated bytes of a gzip file (several members are one stream, as gzip -d reads them;
// bytes after the last member that are not gzip are ignored): limit_exceeded "PATH: inflates to
// more than 2 GiB" when the stream holds more than max_bytes. A file without the gzip magic is
// corrupt, not passed through.
StatusOr<std::vector<uint8_t>> read_gzip_file(const std::string& path, uint64_t max_bytes);

// The first bytes of a gzip file: at most max_bytes + 1 of them, so that a caller that wants a
// header, or exactly max_bytes, learns that the stream holds more without inflating the rest.
StatusOr<std::vector<uint8_t>> read_gzip_prefix(const std::string& path, uint64_t max_bytes);

// gzip compression in memory (one member), for tests and fuzz targets that make .gz inputs.
std::vector<uint8_t> gzip_bytes(const uint8_t* data, size_t size);

}  // namespace ibrac
