// A folder of its own for each test: unique per process and per test (mkdtemp), removed at the
// end. Tests never share a fixed file or folder name, as CTest runs them side by side.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <system_error>

class TemporaryFolder {
 public:
  TemporaryFolder() {
    std::string pattern = (std::filesystem::temp_directory_path() / "ctol-test-XXXXXX").string();
    if (::mkdtemp(pattern.data()) == nullptr) {
      throw std::runtime_error("cannot create a temporary folder from " + pattern);
    }
    path_ = pattern;
  }
  ~TemporaryFolder() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;

  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// The staging folders `.<name>.staging-*` a ResultFolder leaves beside `target` (tests of
// result folders count them: none may stay after a run).
inline std::size_t staging_folders_beside(const std::filesystem::path& target) {
  std::string prefix = ".";  // appended, not "." + name + ...: GCC 12 warns on that (-Wrestrict)
  prefix += target.filename().string();
  prefix += ".staging-";
  std::size_t count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(target.parent_path())) {
    if (entry.path().filename().string().starts_with(prefix)) ++count;
  }
  return count;
}
