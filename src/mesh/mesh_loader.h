// Reading mesh files into TriangleMesh, and placing a model in the frame mesh scenes share.
//
// Files are untrusted: every failure is a one-line Status that names the file and says what is
// wrong (missing, unknown format, assimp's own message, gzip damage, no triangles, non-finite
// coordinates, limits). Gzipped files are inflated into memory (fileio/file_reader.h), never
// beyond kMaxInflatedBytes, and handed to assimp with the inner extension as the format hint.
// Assimp's logger is never created, so it stays silent.
#pragma once

#include <cstddef>
#include <string>

#include "base/status.h"
#include "fileio/file_format.h"
#include "mesh/mesh_scene.h"

namespace ibrac {

inline constexpr size_t kMaxInflatedBytes = size_t{2} << 30;   // 2 GiB, a gzipped mesh file
inline constexpr size_t kMaxFileTriangles = size_t{50} << 20;  // after instancing

// The file's triangles in its own coordinates, node transforms applied, vertices with equal
// positions joined, degenerate triangles dropped; materials from the file's diffuse colors.
// `as`: the format the file's bytes show (fileio/file_format.h), read as that whatever its
// name says; null: the format its extension names. Formats: OBJ, PLY, STL, glTF/GLB and OFF
// (tested and fuzzed), and every other format assimp has an importer for.
// The reading runs in a child process with memory, CPU and wall-clock limits
// (mesh/isolated_reader.h): a file that crashes or hangs assimp is an error, nothing more.
StatusOr<TriangleMesh> read_mesh_file(const std::string& path, const SniffedFile* as = nullptr);
// The same in this process: for the child itself and for the fuzz target, whose coverage
// and sanitizers must see the reading.
StatusOr<TriangleMesh> read_mesh_file_in_process(const std::string& path,
                                                 const SniffedFile* as = nullptr);

// Scales and moves the mesh so that its largest side is `size`, it is centered at x = z = 0 and
// its lowest point is at y = 0.
void place_on_ground(TriangleMesh* mesh, double size = 2.0);

// Adds a checkered, slightly reflective square under a placed model (its top at y = 0 minus a
// hair, so the model's base does not fight with it), about 2.2 times the model's footprint.
void add_ground_plane(TriangleMesh* mesh);

// read_mesh_file, turned so that settings.up becomes +y, place_on_ground and (unless
// !settings.floor) add_ground_plane, with the lighting of file scenes.
StatusOr<MeshScene> load_mesh_file_scene(const std::string& path,
                                         const MeshSettings& settings = MeshSettings{},
                                         const SniffedFile* as = nullptr);

}  // namespace ibrac
