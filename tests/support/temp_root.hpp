// Test support: a folder of this test process under the temporary directory,
// <tmp>/<prefix>_<pid>, removed with everything in it when the process ends (also after
// a failed expectation). Hold one in a function-local static:
//
//   std::string work_dir(const std::string& name) {
//     static const TempRoot root("dexphase_run_outputs");
//     return root.fresh(name);
//   }
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>
#include <system_error>

namespace dexphase::testing {

class TempRoot {
 public:
  explicit TempRoot(const std::string& prefix)
      : pid_(::getpid()),
        path_(std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(pid_))) {
    std::filesystem::create_directories(path_);
  }
  ~TempRoot() {
    if (::getpid() != pid_) return;  // a forked child that exits leaves its parent's folder alone
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempRoot(const TempRoot&) = delete;
  TempRoot& operator=(const TempRoot&) = delete;

  const std::filesystem::path& path() const { return path_; }
  // An empty sub-folder `name` (emptied when it exists).
  std::string fresh(const std::string& name) const {
    const std::filesystem::path p = path_ / name;
    std::filesystem::remove_all(p);
    std::filesystem::create_directories(p);
    return p.string();
  }

 private:
  pid_t pid_;
  std::filesystem::path path_;
};

}  // namespace dexphase::testing
