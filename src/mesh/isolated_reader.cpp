// Mesh reading in a child process (isolated_reader.h).
#include "mesh/isolated_reader.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <new>
#include <vector>

#include "mesh/mesh_loader.h"

#if defined(__SANITIZE_ADDRESS__)
#define IBRAC_ISOLATION_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define IBRAC_ISOLATION_ASAN 1
#endif
#endif

namespace ibrac {
namespace {

constexpr uint32_t kMagic = 0x524d4249;  // "IBMR" little-endian
constexpr uint32_t kVersion = 1;
constexpr uint32_t kMaxMessageBytes = 4096;
constexpr uint64_t kMaxReplyMaterials = 65536;  // mesh_loader.cpp keeps at most 60000

// The reply's fixed part; the arrays follow in this order: message, positions (3 doubles
// each), triangles (3 uint32), material_of_triangle (uint16), materials (6 doubles each).
struct ReplyHeader {
  uint32_t magic = kMagic;
  uint32_t version = kVersion;
  int32_t code = 0;  // StatusCode
  uint32_t message_bytes = 0;
  uint64_t positions = 0;
  uint64_t triangles = 0;
  uint64_t material_of_triangle = 0;
  uint64_t materials = 0;
};

bool write_all(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) return false;
    p += w;
    n -= static_cast<size_t>(w);
  }
  return true;
}

void write_reply(int fd, const StatusOr<TriangleMesh>& r) {
  ReplyHeader h;
  if (!r.ok()) {
    const std::string m = r.status().message().substr(0, kMaxMessageBytes);
    h.code = static_cast<int32_t>(r.status().code());
    h.message_bytes = static_cast<uint32_t>(m.size());
    write_all(fd, &h, sizeof h) && write_all(fd, m.data(), m.size());
    return;
  }
  const TriangleMesh& mesh = *r;
  h.positions = mesh.positions.size();
  h.triangles = mesh.triangles.size();
  h.material_of_triangle = mesh.material_of_triangle.size();
  h.materials = mesh.materials.size();
  std::vector<double> materials;
  for (const Material& m : mesh.materials)
    materials.insert(materials.end(),
                     {m.albedo.x, m.albedo.y, m.albedo.z, m.specular, m.shininess, m.mirror});
  std::vector<double> positions;
  positions.reserve(3 * mesh.positions.size());
  for (const Vec3& p : mesh.positions) positions.insert(positions.end(), {p.x, p.y, p.z});
  write_all(fd, &h, sizeof h) &&
      write_all(fd, positions.data(), positions.size() * sizeof(double)) &&
      write_all(fd, mesh.triangles.data(), mesh.triangles.size() * sizeof mesh.triangles[0]) &&
      write_all(fd, mesh.material_of_triangle.data(),
                mesh.material_of_triangle.size() * sizeof(uint16_t)) &&
      write_all(fd, materials.data(), materials.size() * sizeof(double));
}

// The child: limits, the job, the reply, _exit (no atexit handlers, no flushing of the
// parent's stdio buffers, no destructors of the parent's objects).
[[noreturn]] void child_main(int fd, const MeshReaderLimits& limits,
                             const std::function<void(int)>& work) {
#ifndef IBRAC_ISOLATION_ASAN
  const rlimit as{limits.memory_bytes, limits.memory_bytes};
  setrlimit(RLIMIT_AS, &as);
#endif
  // The soft limit sends SIGXCPU; the hard one, a second later, SIGKILL.
  const rlimit cpu{static_cast<rlim_t>(limits.cpu_seconds),
                   static_cast<rlim_t>(limits.cpu_seconds) + 1};
  setrlimit(RLIMIT_CPU, &cpu);
  signal(SIGPIPE, SIG_DFL);
  work(fd);
  _exit(0);
}

// Reads from the pipe until `n` bytes have come, the child closed it, or the deadline passed.
class PipeReader {
 public:
  PipeReader(int fd, std::chrono::steady_clock::time_point deadline)
      : fd_(fd), deadline_(deadline) {}

  enum Result { kOk, kEnd, kTimeout, kError };

  Result read(void* data, size_t n) {
    char* p = static_cast<char*>(data);
    while (n > 0) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            deadline_ - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0) return kTimeout;
      pollfd pfd{fd_, POLLIN, 0};
      const int ready = ::poll(&pfd, 1, static_cast<int>(std::min<int64_t>(left, 1000)));
      if (ready < 0 && errno == EINTR) continue;
      if (ready < 0) return kError;
      if (ready == 0) continue;
      const ssize_t got = ::read(fd_, p, n);
      if (got < 0 && errno == EINTR) continue;
      if (got < 0) return kError;
      if (got == 0) return kEnd;
      p += got;
      n -= static_cast<size_t>(got);
    }
    return kOk;
  }

 private:
  int fd_;
  std::chrono::steady_clock::time_point deadline_;
};

std::string signal_text(int sig) {
  const char* name = sigabbrev_np(sig);
  return "signal " + std::to_string(sig) + (name ? std::string(" SIG") + name : std::string());
}

// Reads and checks the reply. On failure the Status says what was wrong with it; `timed_out`
// tells the deadline apart from a reply cut short.
StatusOr<TriangleMesh> read_reply(PipeReader& in, bool* timed_out) {
  auto fail = [&](PipeReader::Result r, const char* what) -> Status {
    if (r == PipeReader::kTimeout) *timed_out = true;
    return corrupt(std::string("its reply ended before ") + what);
  };
  ReplyHeader h;
  if (auto r = in.read(&h, sizeof h); r != PipeReader::kOk) return fail(r, "its header");
  if (h.magic != kMagic || h.version != kVersion)
    return corrupt("its reply does not start with the reply header");
  if (h.code < 0 || h.code > static_cast<int32_t>(StatusCode::kInternal))
    return corrupt("its reply has status code " + std::to_string(h.code));
  if (h.code != 0) {
    if (h.message_bytes > kMaxMessageBytes || h.positions || h.triangles ||
        h.material_of_triangle || h.materials)
      return corrupt("its error reply has sizes an error does not have");
    std::string message(h.message_bytes, '\0');
    if (auto r = in.read(message.data(), message.size()); r != PipeReader::kOk)
      return fail(r, "its message");
    for (char& c : message)
      if (c == '\n' || c == '\r') c = ' ';
    return Status(static_cast<StatusCode>(h.code), message);
  }
  // Counts before any allocation: what the loader itself would never exceed.
  if (h.message_bytes != 0 || h.triangles == 0 || h.triangles > kMaxFileTriangles ||
      h.positions == 0 || h.positions > 3 * h.triangles ||
      (h.material_of_triangle != 0 && h.material_of_triangle != h.triangles) ||
      h.materials > kMaxReplyMaterials)
    return corrupt("its reply claims " + std::to_string(h.positions) + " vertices, " +
                   std::to_string(h.triangles) + " triangles and " + std::to_string(h.materials) +
                   " materials, beyond the loader's limits");
  TriangleMesh mesh;
  std::vector<double> positions(3 * h.positions);
  if (auto r = in.read(positions.data(), positions.size() * sizeof(double)); r != PipeReader::kOk)
    return fail(r, "its vertices");
  mesh.positions.reserve(h.positions);
  for (size_t i = 0; i < positions.size(); i += 3) {
    const Vec3 p(positions[i], positions[i + 1], positions[i + 2]);
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z))
      return corrupt("its reply has a non-finite vertex");
    mesh.positions.push_back(p);
  }
  positions = {};
  mesh.triangles.resize(h.triangles);
  if (auto r = in.read(mesh.triangles.data(), mesh.triangles.size() * sizeof mesh.triangles[0]);
      r != PipeReader::kOk)
    return fail(r, "its triangles");
  for (const auto& t : mesh.triangles)
    for (const uint32_t v : t)
      if (v >= h.positions) return corrupt("its reply has a triangle beyond its vertices");
  mesh.material_of_triangle.resize(h.material_of_triangle);
  if (auto r = in.read(mesh.material_of_triangle.data(),
                       mesh.material_of_triangle.size() * sizeof(uint16_t));
      r != PipeReader::kOk)
    return fail(r, "its materials per triangle");
  for (const uint16_t m : mesh.material_of_triangle)
    if (m >= h.materials) return corrupt("its reply has a triangle beyond its materials");
  std::vector<double> materials(6 * h.materials);
  if (auto r = in.read(materials.data(), materials.size() * sizeof(double)); r != PipeReader::kOk)
    return fail(r, "its materials");
  for (size_t i = 0; i < materials.size(); i += 6) {
    for (size_t k = 0; k < 6; ++k)
      if (!std::isfinite(materials[i + k])) return corrupt("its reply has a non-finite material");
    mesh.materials.push_back(Material{Vec3(materials[i], materials[i + 1], materials[i + 2]),
                                      materials[i + 3], materials[i + 4], materials[i + 5]});
  }
  char extra;
  if (in.read(&extra, 1) != PipeReader::kEnd) return corrupt("its reply goes on after its end");
  return mesh;
}

StatusOr<TriangleMesh> run(const std::string& what, const MeshReaderLimits& limits,
                           const std::function<void(int)>& work) {
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    return io_error(what + ": cannot start the mesh reader (pipe: " + std::strerror(errno) + ")");
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int e = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    return io_error(what + ": cannot start the mesh reader (fork: " + std::strerror(e) + ")");
  }
  if (pid == 0) {
    ::close(fds[0]);
    child_main(fds[1], limits, work);
  }
  ::close(fds[1]);
  PipeReader in(fds[0],
                std::chrono::steady_clock::now() + std::chrono::seconds(limits.wall_seconds));
  bool timed_out = false;
  StatusOr<TriangleMesh> reply = read_reply(in, &timed_out);
  // Whatever the reply, the child must go: killed if it is still there (timed out, or a
  // malformed reply and still writing), then reaped.
  int status = 0;
  if (timed_out || !reply.ok()) ::kill(pid, SIGKILL);
  ::close(fds[0]);
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const std::string reader = what + ": the mesh reader ";
  if (timed_out)
    return limit_exceeded(reader + "took more than " + std::to_string(limits.wall_seconds) +
                          " s and was stopped");
  if (WIFSIGNALED(status) && WTERMSIG(status) == SIGXCPU)
    return limit_exceeded(reader + "used more than " + std::to_string(limits.cpu_seconds) +
                          " s of CPU time and was stopped");
  if (WIFSIGNALED(status) && WTERMSIG(status) != SIGKILL)
    return corrupt(reader + "crashed (" + signal_text(WTERMSIG(status)) +
                   "); the file is damaged or hostile");
  if (WIFSIGNALED(status) && reply.ok())
    return corrupt(reader + "was killed (" + signal_text(WTERMSIG(status)) + ")");
  // A sanitizer's report, or any exit but our own _exit(0), is a crash too.
  if (WIFEXITED(status) && WEXITSTATUS(status) != 0)
    return corrupt(reader + "crashed (exit status " + std::to_string(WEXITSTATUS(status)) +
                   "); the file is damaged or hostile");
  if (!reply.ok() && reply.status().code() == StatusCode::kCorrupt &&
      reply.status().message().starts_with("its "))
    return corrupt(reader + "failed: " + reply.status().message() +
                   (WIFSIGNALED(status) ? " (" + signal_text(WTERMSIG(status)) + ")" : ""));
  return reply;
}

}  // namespace

StatusOr<TriangleMesh> run_mesh_reader_isolated(const std::string& what,
                                                const MeshReaderLimits& limits,
                                                const MeshReadJob& job) {
  return run(what, limits, [&](int fd) {
    StatusOr<TriangleMesh> r = corrupt("no result");
    try {
      r = job();
    } catch (const std::bad_alloc&) {
      r = limit_exceeded(what + ": reading it needs more than the mesh reader's " +
                         std::to_string(limits.memory_bytes >> 20) + " MiB memory limit");
    } catch (...) {
      r = corrupt(what + ": the mesh reader failed");
    }
    // Assimp catches std::bad_alloc itself and reports it as its error text.
    if (!r.ok() && r.status().message().find("bad_alloc") != std::string::npos)
      r = limit_exceeded(what + ": reading it needs more than the mesh reader's " +
                         std::to_string(limits.memory_bytes >> 20) + " MiB memory limit");
    write_reply(fd, r);
  });
}

StatusOr<TriangleMesh> read_mesh_file(const std::string& path, const SniffedFile* as) {
  return run_mesh_reader_isolated(path, MeshReaderLimits{},
                                  [&] { return read_mesh_file_in_process(path, as); });
}

StatusOr<TriangleMesh> run_mesh_reader_isolated_raw(const std::string& what,
                                                    const MeshReaderLimits& limits,
                                                    const std::function<void(int fd)>& raw) {
  return run(what, limits, raw);
}

}  // namespace ibrac
