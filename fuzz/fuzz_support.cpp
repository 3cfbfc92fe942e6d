#include "fuzz_support.h"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <system_error>

namespace ibrac::fuzz {
namespace {

// The folder lives as long as the process; a crash leaves it behind in $TMPDIR for inspection.
struct TempFolder {
  std::filesystem::path path;
  TempFolder() {
    std::error_code ec;
    std::filesystem::path base = std::filesystem::temp_directory_path(ec);
    if (ec) base = "/tmp";
    std::string pattern = (base / "ibrac_fuzz_XXXXXX").string();
    if (!mkdtemp(pattern.data())) {
      std::perror("ibrac fuzz: mkdtemp");
      std::abort();
    }
    path = pattern;
  }
  ~TempFolder() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
};

}  // namespace

std::string write_temp_file(const std::string& name, std::span<const uint8_t> bytes) {
  static TempFolder folder;
  const std::string path = (folder.path / name).string();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()),
            static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "ibrac fuzz: cannot write %s\n", path.c_str());
    std::abort();
  }
  return path;
}

}  // namespace ibrac::fuzz
