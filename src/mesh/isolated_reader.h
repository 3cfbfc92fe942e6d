// Reading a mesh file in a child process, so that a file that crashes or hangs the mesh
// library (assimp, which is not ours: fuzz/README.md records a heap corruption inside Debian's
// 5.2.5) costs one clear error and never the process that asked, e.g. a running server.
//
// The child is a fork() of the caller that runs only the reading: it gets an address-space
// limit (RLIMIT_AS) and a CPU-time limit (RLIMIT_CPU), the parent a wall-clock deadline after
// which it kills the child. The child sends the triangles back over a pipe in a small framing
// (magic, version, status, counts, arrays) that the parent checks before it allocates
// anything: the counts against the loader's own limits, every index against its array, every
// coordinate finite. A child that dies, is killed, overruns a limit or sends a malformed
// reply gives one error line naming the file and what happened.
//
// fork() without exec keeps only the calling thread in the child; glibc's malloc is made safe
// for that (its arenas are locked around fork), and the child touches nothing else of the
// parent's threads: it reads the file, writes the pipe and leaves with _exit.
#pragma once

#include <cstdint>
#include <functional>
#include <string>

#include "base/status.h"
#include "mesh/mesh_scene.h"

namespace ibrac {

struct MeshReaderLimits {
  // Address space of the child (RLIMIT_AS). Assimp needs a few hundred bytes per triangle
  // while it reads; 8 GiB is room for about 20 million. Not applied in sanitizer builds,
  // whose shadow memory reserves terabytes of address space.
  uint64_t memory_bytes = uint64_t{8} << 30;
  int cpu_seconds = 300;   // CPU time of the child (RLIMIT_CPU)
  int wall_seconds = 600;  // then the parent kills it
};

// What the child does: read the file (or, in tests, anything else) and return the triangles.
using MeshReadJob = std::function<StatusOr<TriangleMesh>()>;

// Runs `job` in a child process under `limits` and returns what it returned, checked. `what`
// names the file in the errors the parent makes ("PATH: the mesh reader crashed ...").
StatusOr<TriangleMesh> run_mesh_reader_isolated(const std::string& what,
                                                const MeshReaderLimits& limits,
                                                const MeshReadJob& job);

// For tests of the framing: the child writes whatever `raw` writes to the pipe's fd, then
// exits 0.
StatusOr<TriangleMesh> run_mesh_reader_isolated_raw(const std::string& what,
                                                    const MeshReaderLimits& limits,
                                                    const std::function<void(int fd)>& raw);

}  // namespace ibrac
