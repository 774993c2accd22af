// A temporary directory of one test alone: mkdtemp under $TMPDIR (else /tmp), so neither two tests nor two
// clones running the suite at the same time ever share a path (a fixed name, or a folder of gtest's TempDir(),
// is shared by every clone on the machine). Removed when the test passed; kept, and named on stderr, when it
// failed, for the post-mortem.
#pragma once

#include <gtest/gtest.h>
#include <stdlib.h>

#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <string>

namespace coopnav::test {

/// A fresh directory $TMPDIR/coopnav_<name>_XXXXXX (exists on return; never removed).
inline std::filesystem::path make_temp_dir(const std::string& name) {
  const char* tmp = std::getenv("TMPDIR");
  std::string templ =
      (std::filesystem::path(tmp && *tmp ? tmp : "/tmp") / ("coopnav_" + name + "_XXXXXX")).string();
  if (!::mkdtemp(templ.data())) throw std::runtime_error("mkdtemp " + templ + ": " + std::strerror(errno));
  return templ;
}

class TestDir {
public:
  explicit TestDir(const std::string& name) : path_(make_temp_dir(name)) {}
  ~TestDir() {
    if (::testing::Test::HasFailure()) {
      std::fprintf(stderr, "test directory kept (the test failed): %s\n", path_.c_str());
      return;
    }
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TestDir(const TestDir&) = delete;
  TestDir& operator=(const TestDir&) = delete;

  const std::filesystem::path& path() const { return path_; }
  operator const std::filesystem::path&() const { return path_; }
  std::filesystem::path operator/(const std::filesystem::path& p) const { return path_ / p; }
  std::string string() const { return path_.string(); }

private:
  std::filesystem::path path_;
};

}  // namespace coopnav::test
