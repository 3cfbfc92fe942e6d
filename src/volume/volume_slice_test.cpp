// Slices and the file-space readings they carry (issue 12): a NIfTI file built here byte by
// byte with a known sform (a turn with a shear) or qform (a quaternion), scaled int16 samples
// of a closed form, read back through the loader; every slice pixel must show the voxel and
// value the closed form says, and every voxel the physical coordinate the transform says. NRRD
// headers with known space directions and origin, likewise.
#include "volume/volume_slice.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include "volume/volume_io.h"

namespace ibrac {
namespace {

using Bytes = std::vector<uint8_t>;

template <typename T>
void put(Bytes* b, size_t at, T v) {  // little-endian host (x86, arm64)
  if (b->size() < at + sizeof(T)) b->resize(at + sizeof(T));
  std::memcpy(b->data() + at, &v, sizeof(T));
}

// A NIfTI-1 header of the standard's layout (offsets from nifti1.h) and no transform yet.
Bytes nifti_header(int nx, int ny, int nz, int16_t datatype, int16_t bitpix,
                   const float pixdim[4]) {
  Bytes b(352, 0);
  put<int32_t>(&b, 0, 348);
  const int16_t dim[8] = {
      3, static_cast<int16_t>(nx), static_cast<int16_t>(ny), static_cast<int16_t>(nz), 1, 1, 1, 1};
  for (int i = 0; i < 8; ++i) put<int16_t>(&b, 40 + 2 * i, dim[i]);
  put<int16_t>(&b, 70, datatype);
  put<int16_t>(&b, 72, bitpix);
  for (int i = 0; i < 4; ++i) put<float>(&b, 76 + 4 * i, pixdim[i]);
  put<float>(&b, 108, 352.0f);  // vox_offset
  std::memcpy(b.data() + 344, "n+1\0", 4);
  return b;
}

std::string write_file(const std::string& name, const Bytes& bytes) {
  const std::string path =
      (std::filesystem::path(testing::TempDir()) / ("ibrac_slice_" + name)).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  return path;
}

constexpr int kNx = 4, kNy = 3, kNz = 2;
int16_t stored(int i, int j, int k) {
  return static_cast<int16_t>(100 * i + 10 * j + k - 50);
}
constexpr float kSlope = 0.5f, kInter = 10.0f;
double file_value(int i, int j, int k) {
  return kSlope * stored(i, j, k) + kInter;
}
// The sform: i mostly anterior (+y), j towards the left (-x), k superior with a shear in x.
constexpr float kSrow[3][4] = {{0, -2, 0.5f, 10}, {1.5f, 0, 0, -20}, {0.25f, 0, 3, 5}};

// int16 samples of stored(), scl_slope/scl_inter, sform_code 1 and a different qform that
// must lose to it.
Bytes sform_file() {
  const float pixdim[4] = {1, 1.5f, 2, 3};
  Bytes b = nifti_header(kNx, kNy, kNz, 4, 16, pixdim);
  put<float>(&b, 112, kSlope);
  put<float>(&b, 116, kInter);
  put<int16_t>(&b, 252, 1);  // qform_code: identity quaternion
  put<int16_t>(&b, 254, 1);  // sform_code
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) put<float>(&b, 280 + 16 * r + 4 * c, kSrow[r][c]);
  for (int k = 0; k < kNz; ++k)
    for (int j = 0; j < kNy; ++j)
      for (int i = 0; i < kNx; ++i) put<int16_t>(&b, b.size(), stored(i, j, k));
  return b;
}

TEST(VolumeSlice, NiftiSformGivesEveryVoxelItsPhysicalCoordinateAndFileValue) {
  StatusOr<VolumeData> d = load_nifti(write_file("sform.nii", sform_file()));
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->physical.space, "RAS");
  for (int k = 0; k < kNz; ++k) {
    for (int j = 0; j < kNy; ++j) {
      for (int i = 0; i < kNx; ++i) {
        const Vec3 p = d->physical.apply(i, j, k);
        for (int r = 0; r < 3; ++r) {
          const double want = kSrow[r][0] * i + kSrow[r][1] * j + kSrow[r][2] * k + kSrow[r][3];
          EXPECT_DOUBLE_EQ(p[r], want) << i << "," << j << "," << k << " row " << r;
        }
        const size_t at = static_cast<size_t>(i + kNx * (j + kNy * k));
        EXPECT_EQ(d->file_values.value(d->grid.values[at]), file_value(i, j, k));
      }
    }
  }
}

// Pixel (u, v) of every slice shows the voxel the radiological layout says (volume_slice.h):
// with this sform world x (patient left) is +j, world y (superior) +k, world z (anterior) +i.
TEST(VolumeSlice, SlicesShowTheVoxelsAndValuesOfTheirPlane) {
  StatusOr<VolumeData> d = load_nifti(write_file("sform_slices.nii", sform_file()));
  ASSERT_TRUE(d.ok()) << d.status().message();
  using Voxel = std::tuple<int, int, int>;
  struct Case {
    SliceOrientation o;
    int count, width, height;
    Voxel (*voxel)(int u, int v, int p);
  };
  const Case cases[] = {
      // Seen from below, anterior up: right = +j, down = posterior = -i.
      {SliceOrientation::kAxial, kNz, kNy, kNx,
       [](int u, int v, int p) {
         return Voxel{kNx - 1 - v, u, p};
       }},
      // Seen from the front: right = +j, down = inferior = -k.
      {SliceOrientation::kCoronal, kNx, kNy, kNz,
       [](int u, int v, int p) {
         return Voxel{p, u, kNz - 1 - v};
       }},
      // Seen from the left: right = posterior = -i, down = -k.
      {SliceOrientation::kSagittal, kNy, kNx, kNz,
       [](int u, int v, int p) {
         return Voxel{kNx - 1 - u, p, kNz - 1 - v};
       }},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(slice_orientation_name(c.o));
    EXPECT_EQ(slice_count(d->orientation, d->grid, c.o), c.count);
    for (int p = 0; p < c.count; ++p) {
      StatusOr<SliceGeometry> g = slice_geometry(d->orientation, d->grid, c.o, p);
      ASSERT_TRUE(g.ok()) << g.status().message();
      ASSERT_EQ(g->width, c.width);
      ASSERT_EQ(g->height, c.height);
      const std::vector<float> values = slice_values(*d, *g);
      ASSERT_EQ(values.size(), static_cast<size_t>(c.width * c.height));
      // The normal: the one file axis the plane does not step along, at the position's index.
      const auto [pi, pj, pk] = c.voxel(0, 0, p);
      const int index[3] = {pi, pj, pk};
      EXPECT_EQ(g->right[g->normal_axis], 0);
      EXPECT_EQ(g->down[g->normal_axis], 0);
      EXPECT_EQ(g->origin[g->normal_axis], index[g->normal_axis]);
      EXPECT_EQ(index[g->normal_axis],
                g->normal_step > 0 ? p : slice_count(d->orientation, d->grid, c.o) - 1 - p);
      std::set<Voxel> seen;
      for (int v = 0; v < g->height; ++v) {
        for (int u = 0; u < g->width; ++u) {
          const Voxel want = c.voxel(u, v, p);
          const Voxel got{g->origin[0] + u * g->right[0] + v * g->down[0],
                          g->origin[1] + u * g->right[1] + v * g->down[1],
                          g->origin[2] + u * g->right[2] + v * g->down[2]};
          EXPECT_EQ(got, want) << "pixel " << u << "," << v;
          const auto [i, j, k] = want;
          EXPECT_EQ(values[static_cast<size_t>(v * g->width + u)], file_value(i, j, k));
          seen.insert(got);
        }
      }
      EXPECT_EQ(seen.size(), values.size());  // every pixel a different voxel of the plane
    }
  }
}

TEST(VolumeSlice, RejectsPositionsOutsideTheVolume) {
  StatusOr<VolumeData> d = load_nifti(write_file("range.nii", sform_file()));
  ASSERT_TRUE(d.ok()) << d.status().message();
  for (const int p : {-1, kNz, 1 << 30}) {
    StatusOr<SliceGeometry> g =
        slice_geometry(d->orientation, d->grid, SliceOrientation::kAxial, p);
    ASSERT_FALSE(g.ok());
    EXPECT_EQ(g.status().message(), "axial position must be 0..1, got " + std::to_string(p));
  }
  EXPECT_EQ(parse_slice_orientation("coronal"), SliceOrientation::kCoronal);
  EXPECT_FALSE(parse_slice_orientation("Coronal").has_value());
}

// qform only: a quarter turn about z (quaternion b = c = 0, d = sqrt(1/2)), voxel sizes 2, 3, 4
// and qfac -1 (pixdim[0]), offset (10, 20, 30): the standard's method 2 gives
// x = 10 - 3 j, y = 20 + 2 i, z = 30 - 4 k. uint8 samples read back as the stored integers.
TEST(VolumeSlice, NiftiQformAndUnscaledBytes) {
  const float pixdim[4] = {-1, 2, 3, 4};
  Bytes b = nifti_header(2, 2, 2, 2, 8, pixdim);
  put<int16_t>(&b, 252, 1);
  put<float>(&b, 264, std::sqrt(0.5f));  // quatern_d
  put<float>(&b, 268, 10.0f);
  put<float>(&b, 272, 20.0f);
  put<float>(&b, 276, 30.0f);
  for (int n = 0; n < 8; ++n) b.push_back(static_cast<uint8_t>(7 + 31 * n));
  StatusOr<VolumeData> d = load_nifti(write_file("qform.nii", b));
  ASSERT_TRUE(d.ok()) << d.status().message();
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 2; ++j) {
      for (int i = 0; i < 2; ++i) {
        const Vec3 p = d->physical.apply(i, j, k);
        EXPECT_NEAR(p.x, 10 - 3 * j, 1e-5);
        EXPECT_NEAR(p.y, 20 + 2 * i, 1e-5);
        EXPECT_NEAR(p.z, 30 - 4 * k, 1e-5);
        const int n = i + 2 * (j + 2 * k);
        EXPECT_EQ(d->file_values.value(d->grid.values[static_cast<size_t>(n)]), 7 + 31 * n);
      }
    }
  }
}

// NRRD (volume_io_nrrd.cpp physical_of): the space directions are the matrix's columns, one
// per file axis, the space origin its last column, the space's name kept as the header gives
// it; a header without a 3-D space (or with a direction of "none") gives the spacing alone.
Bytes nrrd_file(const std::string& fields) {
  const std::string head =
      "NRRD0005\ntype: uint8\ndimension: 3\nsizes: 4 3 2\nencoding: raw\n" + fields + "\n";
  Bytes b(head.begin(), head.end());
  for (int n = 0; n < 24; ++n) b.push_back(static_cast<uint8_t>(n));
  return b;
}

TEST(VolumeSlice, NrrdSpaceDirectionsAndOriginGiveEveryVoxelItsPhysicalCoordinate) {
  // i mostly posterior, j to the left with a shear along S, k superior; origin off zero.
  const double dir[3][3] = {{0.25, 1.5, 0}, {-2, 0, 0.3}, {0, 0, 2.5}};
  const double origin[3] = {10, -20.5, 30.25};
  StatusOr<VolumeData> d = load_nrrd(
      write_file("space.nrrd", nrrd_file("space: left-posterior-superior\n"
                                         "space directions: (0.25,1.5,0) (-2,0,0.3) (0,0,2.5)\n"
                                         "space origin: (10,-20.5,30.25)\n")));
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->physical.space, "LPS");
  for (int k = 0; k < 2; ++k) {
    for (int j = 0; j < 3; ++j) {
      for (int i = 0; i < 4; ++i) {
        const Vec3 p = d->physical.apply(i, j, k);
        for (int r = 0; r < 3; ++r) {
          const double want = origin[r] + i * dir[0][r] + j * dir[1][r] + k * dir[2][r];
          EXPECT_DOUBLE_EQ(p[r], want) << i << "," << j << "," << k << " row " << r;
        }
      }
    }
  }
}

TEST(VolumeSlice, NrrdWithoutASpaceUsesTheSpacing) {
  StatusOr<VolumeData> d = load_nrrd(write_file("spacings.nrrd", nrrd_file("spacings: 0.5 2 3\n")));
  ASSERT_TRUE(d.ok()) << d.status().message();
  EXPECT_EQ(d->physical.space, "");
  const Vec3 p = d->physical.apply(3, 2, 1);
  EXPECT_DOUBLE_EQ(p.x, 1.5);
  EXPECT_DOUBLE_EQ(p.y, 4.0);
  EXPECT_DOUBLE_EQ(p.z, 3.0);

  // "space dimension: 3" names no space; no origin means the origin is 0.
  StatusOr<VolumeData> u = load_nrrd(
      write_file("unnamed.nrrd",
                 nrrd_file("space dimension: 3\nspace directions: (0,1,0) (2,0,0) (0,0,-1)\n")));
  ASSERT_TRUE(u.ok()) << u.status().message();
  EXPECT_EQ(u->physical.space, "unnamed");
  const Vec3 q = u->physical.apply(3, 2, 1);
  EXPECT_DOUBLE_EQ(q.x, 4.0);
  EXPECT_DOUBLE_EQ(q.y, 3.0);
  EXPECT_DOUBLE_EQ(q.z, -1.0);

  // An axis without a direction: no matrix, the spacing alone (1 where none is given).
  StatusOr<VolumeData> n = load_nrrd(write_file(
      "none.nrrd",
      nrrd_file("space: right-anterior-superior\nspace directions: none (2,0,0) (0,0,1)\n")));
  ASSERT_TRUE(n.ok()) << n.status().message();
  EXPECT_EQ(n->physical.space, "");
  const Vec3 r = n->physical.apply(3, 2, 1);
  EXPECT_DOUBLE_EQ(r.x, 3 * n->grid.spacing[0]);
  EXPECT_DOUBLE_EQ(r.y, 2 * n->grid.spacing[1]);
  EXPECT_DOUBLE_EQ(r.z, 1 * n->grid.spacing[2]);
}

}  // namespace
}  // namespace ibrac
