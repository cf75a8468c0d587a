// `dexphase graph SCENE -o FILE.dot|FILE.svg [--set PATH=VALUE]...`: the task's
// phase/event diagram (task_graph.hpp), as DOT or rendered to SVG by Graphviz `dot`.
// The diagram needs the task only: the hand's URDF is not loaded (a hand that does not
// load yet can still have its task drawn; `check` says what is wrong with the hand).
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iostream>

#include "command.hpp"
#include "dexphase/record/run_outputs.hpp"
#include "dexphase/record/task_graph.hpp"

extern char** environ;

namespace dexphase::apps {
namespace {

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// `dot -Tsvg -o out`, fed `dot_text` on its standard input. Returns an empty string on
// success, else what went wrong.
std::string render_svg(const std::string& dot_text, const std::string& out) {
  int fds[2];
  if (pipe(fds) != 0) return std::string("pipe: ") + std::strerror(errno);

  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
  posix_spawn_file_actions_addclose(&actions, fds[0]);
  posix_spawn_file_actions_addclose(&actions, fds[1]);
  std::string arg0 = "dot", arg1 = "-Tsvg", arg2 = "-o", arg3 = out;
  char* argv[] = {arg0.data(), arg1.data(), arg2.data(), arg3.data(), nullptr};
  pid_t pid = 0;
  const int spawned = posix_spawnp(&pid, "dot", &actions, nullptr, argv, environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[0]);
  if (spawned != 0) {
    close(fds[1]);
    if (spawned == ENOENT)
      return "Graphviz `dot` was not found on PATH: install graphviz (scripts/setup.sh) or write a .dot file";
    return std::string("cannot run Graphviz `dot`: ") + std::strerror(spawned);
  }

  // a `dot` that dies early must not kill us with SIGPIPE
  struct sigaction ignore = {}, previous = {};
  ignore.sa_handler = SIG_IGN;
  sigaction(SIGPIPE, &ignore, &previous);
  std::size_t written = 0;
  bool write_failed = false;
  while (written < dot_text.size()) {
    const ssize_t n = write(fds[1], dot_text.data() + written, dot_text.size() - written);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      write_failed = true;
      break;
    }
    written += static_cast<std::size_t>(n);
  }
  close(fds[1]);
  sigaction(SIGPIPE, &previous, nullptr);

  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return std::string("waitpid: ") + std::strerror(errno);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && !write_failed) return {};
  if (WIFEXITED(status)) return "Graphviz `dot -Tsvg` failed (exit " + std::to_string(WEXITSTATUS(status)) + ")";
  return "Graphviz `dot -Tsvg` was killed by signal " + std::to_string(WTERMSIG(status));
}

}  // namespace

Command add_graph_command(CLI::App& app) {
  struct Args {
    SceneArgs scene;
    std::string out;
  };
  auto args = std::make_shared<Args>();
  CLI::App* sub = app.add_subcommand(
      "graph", "Draw the task's phases and events (notation of the paper's Figure 1) as DOT or SVG");
  add_scene_args(*sub, args->scene);
  sub->add_option("-o,--output", args->out, "Output file: FILE.dot (Graphviz text) or FILE.svg (needs `dot`)")
      ->required();

  auto run = [args]() {
    const bool svg = ends_with(args->out, ".svg");
    if (!svg && !ends_with(args->out, ".dot")) {
      std::cerr << "dexphase graph: error: --output " << args->out << ": expected a file ending in .dot or .svg\n";
      return kExitBadInput;
    }
    std::optional<control::LoadedScene> scene = load_checked_scene(args->scene, std::cerr, /*load_hand=*/false);
    if (!scene) return kExitBadInput;
    const std::string dot_text = record::task_to_dot(scene->spec.task);

    if (svg) {
      const std::string failure = render_svg(dot_text, args->out);
      if (!failure.empty()) {
        std::cerr << "dexphase graph: error: " << failure << "\n";
        return kExitFailure;
      }
      return kExitOk;
    }
    try {
      record::write_text_file(args->out, dot_text);  // all of it or nothing
    } catch (const std::exception& e) {
      std::cerr << "dexphase graph: error: " << e.what() << "\n";
      return kExitFailure;
    }
    return kExitOk;
  };
  return {sub, run};
}

}  // namespace dexphase::apps
