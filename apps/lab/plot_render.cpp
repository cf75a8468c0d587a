#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "lab/plot_figures.hpp"

extern char** environ;

namespace dexphase::apps {

namespace fs = std::filesystem;

std::string find_gnuplot() {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::string dirs = path;
  std::size_t start = 0;
  while (start <= dirs.size()) {
    const std::size_t colon = dirs.find(':', start);
    std::string dir = dirs.substr(start, colon == std::string::npos ? std::string::npos : colon - start);
    if (dir.empty()) dir = ".";
    const std::string candidate = dir + "/gnuplot";
    struct stat st {};
    if (::stat(candidate.c_str(), &st) == 0 && S_ISREG(st.st_mode) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
    if (colon == std::string::npos) break;
    start = colon + 1;
  }
  return {};
}

std::string render_figure(const std::string& gnuplot, const Figure& figure, const std::string& png) {
  const fs::path script =
      fs::temp_directory_path() / ("dexphase-plot-" + std::to_string(::getpid()) + "-" + fs::path(png).stem().string() + ".gp");
  {
    std::ofstream f(script, std::ios::binary | std::ios::trunc);
    f << figure.script;
    if (!f) return script.string() + ": cannot write the gnuplot script: " + std::strerror(errno);
  }
  std::string arg0 = "gnuplot", arg1 = script.string();
  char* argv[] = {arg0.data(), arg1.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawn(&pid, gnuplot.c_str(), nullptr, nullptr, argv, environ);
  if (spawned != 0) return "cannot run " + gnuplot + ": " + std::strerror(spawned);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    return "gnuplot failed on " + script.string() +
           (WIFEXITED(status) ? " (exit " + std::to_string(WEXITSTATUS(status)) + ")"
                              : " (signal " + std::to_string(WTERMSIG(status)) + ")");
  std::error_code ec;
  if (!fs::exists(png, ec) || fs::file_size(png, ec) == 0) return "gnuplot wrote no " + png + " (script " + script.string() + ")";
  fs::remove(script, ec);
  return {};
}

}  // namespace dexphase::apps
