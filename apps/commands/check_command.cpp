// `dexphase check SCENE [--set PATH=VALUE]...`: load a scene, check its task, report.
// `dexphase check SUITE`: a suite file (docs/suites.md): the suite, then every case's scene
// with its overrides (and the command line's --set before them).
// `dexphase check SCENE --hand`: and print the hand as loaded (joints, fingers' pads, collision).
// `dexphase check --list-types [--format text|markdown]`: every plugin type and its params.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <sstream>
#include <string>

#include <yaml-cpp/yaml.h>

#include "command.hpp"
#include "dexphase/control/core/registry.hpp"
#include "lab/suite_spec.hpp"

namespace dexphase::apps {
namespace {

// "1 phase", "3 phases"
std::string count(std::size_t n, const std::string& noun) {
  return std::to_string(n) + " " + noun + (n == 1 ? "" : "s");
}

std::string vec(const Eigen::Vector3d& v) {
  // no "-0.0000": what rounds to zero prints as 0
  auto r = [](double x) { return std::abs(x) < 5e-5 ? 0.0 : x; };
  char buf[96];
  std::snprintf(buf, sizeof buf, "[%.4f, %.4f, %.4f]", r(v.x()), r(v.y()), r(v.z()));
  return buf;
}

std::string num(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", v);
  return buf;
}

// What a scene's author needs to place the hand and write its task: the joints in q's
// order, each finger's tip and pad in B and in W at initial_q, which way is up in B, and
// the collision geometry the loader built.
void print_hand(const control::LoadedScene& scene, std::ostream& os) {
  const control::HandModel& hand = *scene.hand;
  Eigen::VectorXd q = Eigen::VectorXd::Zero(hand.dof());
  for (const auto& [joint, value] : scene.spec.hand.initial_q) {
    const int d = hand.dof_index(joint);
    if (d >= 0) q[d] = value;
  }
  std::vector<Eigen::Isometry3d> X_BL(hand.links().size());
  hand.forward_kinematics(q, X_BL);
  const Eigen::Isometry3d X_WB = scene.spec.hand.base.isometry();
  const Eigen::Vector3d g_W = scene.spec.physics.gravity;

  std::size_t followers = 0;
  for (const control::Joint& j : hand.joints()) followers += j.is_follower() ? 1 : 0;
  os << "hand " << hand.name() << " (" << hand.source() << "): " << count(static_cast<std::size_t>(hand.dof()), "actuated joint")
     << ", " << count(followers, "mimic follower") << ", " << count(hand.fingers().size(), "finger") << ", "
     << count(hand.links().size(), "link") << "\n";
  if (g_W.norm() > 0.0)
    os << "  up in B (against gravity): " << vec(X_WB.linear().transpose() * -g_W.normalized()) << "\n";
  os << "  B in W: position " << vec(X_WB.translation()) << "\n";

  os << "joints (q order; at initial_q):\n";
  for (int d = 0; d < hand.dof(); ++d) {
    const control::Joint& j = hand.dof_joint(d);
    const bool prismatic = j.type == control::JointType::kPrismatic;
    os << "  q[" << d << "] " << j.name << ": " << (prismatic ? "prismatic" : "revolute") << " [" << num(j.lower)
       << ", " << num(j.upper) << "] " << (prismatic ? "m" : "rad") << ", effort "
       << (j.effort_limit > 0.0 ? num(j.effort_limit) + (prismatic ? " N" : " N m") : std::string("no limit"))
       << ", q0 " << num(q[d]) << "\n";
  }
  for (const control::Joint& j : hand.joints()) {
    if (!j.is_follower()) continue;
    os << "  follower " << j.name << " = " << num(j.mimic_multiplier) << " * "
       << hand.joints()[static_cast<std::size_t>(j.mimic_of)].name << (j.mimic_offset < 0.0 ? " - " : " + ")
       << num(std::abs(j.mimic_offset)) << "\n";
  }

  os << "fingers (tip: the pad centre; normal: the pad's outward normal):\n";
  for (const control::Finger& f : hand.fingers()) {
    const Eigen::Isometry3d& X = X_BL[static_cast<std::size_t>(f.tip_link)];
    const Eigen::Vector3d p_B = X * f.p_tip_L, n_B = X.linear() * f.pad_normal_L;
    os << "  " << f.name << ": tip link " << hand.links()[static_cast<std::size_t>(f.tip_link)].name << ", joints";
    for (int d : f.dofs) os << " " << hand.dof_joint(d).name;
    os << "\n    in the tip link: tip " << vec(f.p_tip_L) << ", normal " << vec(f.pad_normal_L) << "\n";
    os << "    in B: tip " << vec(p_B) << ", normal " << vec(n_B) << "\n";
    os << "    in W: tip " << vec(X_WB * p_B) << ", normal " << vec(X_WB.linear() * n_B) << "\n";
  }

  std::map<std::string, int> kinds;
  std::size_t hull_vertices = 0, largest = 0, capped = 0;
  std::string largest_link;
  for (const control::Link& l : hand.links()) {
    for (const control::Shape& sh : l.collisions) {
      switch (sh.type) {
        case control::Shape::Type::kBox: ++kinds["box"]; break;
        case control::Shape::Type::kCylinder: ++kinds["cylinder"]; break;
        case control::Shape::Type::kSphere: ++kinds["sphere"]; break;
        case control::Shape::Type::kCapsule: ++kinds["capsule"]; break;
        case control::Shape::Type::kMesh: {
          ++kinds["mesh hull"];
          const std::size_t n = sh.mesh ? sh.mesh->vertices.size() : 0;
          hull_vertices += n;
          capped += sh.mesh && sh.mesh->capped() ? 1 : 0;
          if (n > largest) {
            largest = n;
            largest_link = l.name;
          }
          break;
        }
      }
    }
  }
  os << "collision:";
  if (kinds.empty()) os << " none";
  const char* sep = " ";
  for (const auto& [kind, n] : kinds) {
    os << sep << n << " " << (n == 1 ? kind : kind == "box" ? "boxes" : kind + "s");
    sep = ", ";
  }
  if (hull_vertices > 0)
    os << "; hulls " << hull_vertices << " vertices in all, largest " << largest << " (" << largest_link << "), "
       << capped << " capped";
  os << "\n";
}

// A suite file is a map with `cases` and without a scene's `task` (docs/suites.md). A file
// that does not parse is left to the scene loader, which reports where.
bool is_suite_file(const std::string& file) {
  try {
    const YAML::Node root = YAML::LoadFile(file);
    return root.IsMap() && root["cases"] && !root["task"];
  } catch (const YAML::Exception&) {
    return false;
  }
}

// The suite (its own errors, FILE:LINE:COL), then each case's scene as `dexphase suite`
// would load it. Exit 2 when anything has an error.
int check_suite(const SceneArgs& args) {
  control::Diagnostics diags;
  const Suite suite = load_suite(args.file, diags);
  for (const control::Diagnostic& d : diags.items()) std::cerr << d.str() << "\n";
  if (diags.has_errors()) {
    std::cerr << args.file << ": " << diags.error_count() << " error(s), " << diags.warning_count() << " warning(s)\n";
    return kExitBadInput;
  }
  std::size_t bad = 0, warnings = diags.warning_count();
  std::map<std::string, int> scenes;
  for (const SuiteCase& c : suite.cases) {
    ++scenes[c.scene];
    SceneArgs a;
    a.file = c.scene;
    a.sets = args.sets;
    a.sets.insert(a.sets.end(), c.sets.begin(), c.sets.end());
    std::ostringstream err;
    const std::optional<control::LoadedScene> scene = load_checked_scene(a, err);
    if (scene) warnings += scene->diagnostics.warning_count();
    if (!scene) ++bad;
    if (!err.str().empty())
      std::cerr << c.where << ": case " << c.name << (scene ? ":\n" : ": its scene does not load:\n") << err.str();
  }
  if (bad > 0) {
    std::cerr << args.file << ": " << count(bad, "case") << " of " << suite.cases.size() << " with errors\n";
    return kExitBadInput;
  }
  std::cout << args.file << ": ok: suite " << suite.name << ", " << count(suite.cases.size(), "case") << " on "
            << count(scenes.size(), "scene") << ", " << count(warnings, "warning") << "\n";
  return kExitOk;
}

}  // namespace

Command add_check_command(CLI::App& app) {
  auto args = std::make_shared<SceneArgs>();
  CLI::App* sub = app.add_subcommand("check", "Load a scene and check its task, or a suite file and every case's "
                                              "scene: print every error and warning (FILE:LINE:COL: ...); exit 2 "
                                              "when there are errors");
  add_scene_args(*sub, *args);
  auto list_types = std::make_shared<bool>(false);
  auto format = std::make_shared<std::string>("text");
  sub->get_option("SCENE")->required(false);
  sub->add_flag("--list-types", *list_types,
                "Print every plugin type by kind with its parameters (from the types' manifests) and exit");
  auto show_hand = std::make_shared<bool>(false);
  sub->add_flag("--hand", *show_hand,
                "Also print the loaded hand: joints in q's order, each finger's tip and pad normal in the tip link, "
                "in B and in W at initial_q, which way is up in B, and the collision geometry");
  sub->add_option("--format", *format, "Format of --list-types: text or markdown (docs/scene-format.md's tables)")
      ->check(CLI::IsMember({"text", "markdown"}));

  auto run = [sub, args, list_types, format, show_hand]() {
    if (*list_types) {
      std::cout << control::Registry::builtin().describe_types(*format == "markdown"
                                                                   ? control::Registry::ListFormat::kMarkdown
                                                                   : control::Registry::ListFormat::kText);
      return kExitOk;
    }
    if (args->file.empty()) {
      std::cerr << "dexphase: error: check: SCENE is required (or --list-types)\n" << sub->help(sub->get_parent()->get_name());
      return kExitBadInput;
    }
    if (is_suite_file(args->file)) return check_suite(*args);
    std::optional<control::LoadedScene> scene = load_checked_scene(*args, std::cerr);
    if (!scene) return kExitBadInput;

    // one line: what the task is made of
    const control::TaskSpec& task = scene->spec.task;
    std::size_t managers = 0, chains = 0;
    for (const control::PhaseSpec& p : task.phases) {
      if (p.type == control::PhaseType::kManager) ++managers;
      chains += p.chains.size();
    }
    std::cout << args->file << ": ok: " << count(task.phases.size(), "phase") << " (" << count(managers, "manager")
              << "), " << count(task.events.size(), "event") << ", " << count(task.features.size(), "feature")
              << ", " << count(chains, "chain") << ", " << count(scene->diagnostics.warning_count(), "warning")
              << "\n";
    if (*show_hand && scene->hand) print_hand(*scene, std::cout);
    return kExitOk;
  };
  return {sub, run};
}

}  // namespace dexphase::apps
