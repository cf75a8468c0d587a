// check_task: one test per structural rule, on tasks written as YAML (through the
// loader, which runs check_task) and on tasks built in code.
#include "dexphase/control/spec/task_check.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "dexphase/control/core/builtin_event.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::control {
namespace {

using Strings = std::vector<std::string>;
const std::string kExamples = std::string(DEXPHASE_SCENES_DIR) + "/examples";

// A scene around `task`: the task's first line is line 3 of "test.yaml".
LoadedScene load_task(const std::string& task, bool with_hand = false) {
  LoadOptions o;
  o.load_hand = with_hand;
  return load_scene_string("hand: {urdf: ../hands/two_finger.urdf}\ntask:\n" + task, "test.yaml", kExamples, o);
}

Strings by_severity(const Diagnostics& d, Severity s) {
  Strings out;
  for (const auto& item : d.items())
    if (item.severity == s) out.push_back(item.str());
  return out;
}
Strings errors(const LoadedScene& s) { return by_severity(s.diagnostics, Severity::kError); }
Strings warnings(const LoadedScene& s) { return by_severity(s.diagnostics, Severity::kWarning); }

// Top runs chain main: A (1 s timeout) -> B (terminal).
const std::string kValid = R"(  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A, B]}
    - name: A
      timeout_s: 1
      exits: {timeout: B}
    - name: B
      outcome: success
)";

TEST(TaskCheck, ValidTaskHasNoDiagnostics) {
  const auto s = load_task(kValid);
  EXPECT_TRUE(s.diagnostics.empty()) << s.diagnostics.str();
}

TEST(TaskCheck, ExamplesHaveNoDiagnosticsWithHandAndRegistry) {
  for (const char* name : {"two_finger_grasp.yaml", "full_scene.yaml"}) {
    const auto s = load_scene_file(kExamples + "/" + name);
    ASSERT_TRUE(s.hand.has_value()) << name;
    EXPECT_TRUE(s.diagnostics.empty()) << name << "\n" << s.diagnostics.str();
    Diagnostics again;
    check_task(s.spec.task, &*s.hand, &Registry::builtin(), again);
    EXPECT_TRUE(again.empty()) << again.str();
  }
}

// --- the root ---

TEST(TaskCheck, RootMustExist) {
  const auto s = load_task("  root: Tp\n" + kValid);
  EXPECT_EQ(errors(s), (Strings{"test.yaml:3:3: error: task.root: the root phase `Tp` does not exist; did you mean "
                                "`Top`?",
                                "test.yaml:5:7: error: task.phases.Top: phase `Top` is not part of any chain"}));
}

TEST(TaskCheck, RootMustBeAManager) {
  const auto s = load_task("  phases:\n    - {name: Top, outcome: success}\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:4:7: error: task.phases.Top: the root phase `Top` must be a manager phase "
                                "(type: manager)"}));
}

TEST(TaskCheck, RootIsInNoChain) {
  const auto s = load_task(R"(  phases:
    - name: Top
      type: manager
      chains: [{name: main, entry: A, phases: [A, Top]}]
    - {name: A, outcome: success}
)");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:6:16: error: task.phases.Top.chains.main.phases: the root phase `Top` "
                                "cannot be part of a chain"}));
}

// --- chains ---

TEST(TaskCheck, EveryPhaseInAChain) {
  const auto s = load_task(kValid + "    - {name: Stray, outcome: success}\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:13:7: error: task.phases.Stray: phase `Stray` is not part of any chain"}));
}

TEST(TaskCheck, NoPhaseInTwoChains) {
  const auto s = load_task(R"(  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A, B]}
        - {name: other, entry: B, phases: [B]}
    - name: A
      timeout_s: 1
      exits: {timeout: B}
    - {name: B, outcome: success}
)");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:8:11: error: task.phases.Top.chains.other.phases: phase `B` is in two "
                                "chains: `main` of `Top` and `other` of `Top`"}));
}

TEST(TaskCheck, ChainEntryIsOneOfItsPhases) {
  std::string task = kValid;
  task.replace(task.find("entry: A"), 8, "entry: Approach");
  EXPECT_EQ(errors(load_task(task)), (Strings{"test.yaml:7:11: error: task.phases.Top.chains.main.entry: the entry "
                                              "`Approach` is not one of the phases of chain `main`"}));
  task = kValid;
  task.replace(task.find("entry: A"), 8, "entry: Bb");
  EXPECT_EQ(errors(load_task(task)), (Strings{"test.yaml:7:11: error: task.phases.Top.chains.main.entry: the entry "
                                              "`Bb` is not one of the phases of chain `main`; did you mean `B`?"}));
}

TEST(TaskCheck, UnknownPhaseInAChain) {
  std::string task = kValid;
  task.replace(task.find("[A, B]"), 6, "[A, B, Lift]");
  EXPECT_EQ(errors(load_task(task)),
            (Strings{"test.yaml:7:11: error: task.phases.Top.chains.main.phases: unknown phase `Lift`"}));
}

TEST(TaskCheck, ManagerWithoutChains) {
  const auto s = load_task(kValid + "    - {name: M, type: manager}\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:13:7: error: task.phases.M: manager phase `M` has no chains",
                                "test.yaml:13:7: error: task.phases.M: phase `M` is not part of any chain"}));
}

// --- exits ---

TEST(TaskCheck, ExitTargetsAPhaseOfTheSameChain) {
  const auto s = load_task(R"(  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A]}
        - {name: side, entry: C, phases: [C]}
    - name: A
      timeout_s: 1
      exits: {timeout: C}
    - {name: C, outcome: success}
)");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:11:24: error: task.phases.A.exits.timeout: phase `C` is not in chain "
                                "`main` (an exit leads to a phase of its own chain)"}));
}

TEST(TaskCheck, ExitToAnUnknownPhase) {
  std::string task = kValid;
  task.replace(task.find("timeout: B"), 10, "timeout: Nowhere");
  EXPECT_EQ(errors(load_task(task)),
            (Strings{"test.yaml:10:24: error: task.phases.A.exits.timeout: unknown phase `Nowhere`",
                     "test.yaml:11:7: error: task.phases.B: phase `B` cannot be reached from `A`, the entry of chain "
                     "`main` of `Top`"}));
}

TEST(TaskCheck, UnknownExitEvent) {
  std::string task = "  events:\n    - {name: contact, context: [{feature: time_in_phase, cdf: {type: step, at: 1}}]}\n" + kValid;
  task.replace(task.find("{timeout: B}"), 12, "{timeout: B, contct: B}");
  EXPECT_EQ(errors(load_task(task)), (Strings{"test.yaml:12:27: error: task.phases.A.exits.contct: unknown exit event "
                                              "`contct`; did you mean `contact`?"}));
}

TEST(TaskCheck, BuiltInEventsNeedTheirSource) {
  std::string task = kValid;
  task.replace(task.find("{timeout: B}"), 12, "{timeout: B, trajectory_done: B, startup_done: B}");
  task.replace(task.find("      timeout_s: 1\n"), 19, "");
  EXPECT_EQ(errors(load_task(task)),
            (Strings{"test.yaml:9:15: error: task.phases.A.exits.timeout: exit on `timeout`, but the phase has no "
                     "`timeout_s`",
                     "test.yaml:9:27: error: task.phases.A.exits.trajectory_done: exit on `trajectory_done`, but the "
                     "phase has no `trajectory`",
                     "test.yaml:9:47: error: task.phases.A.exits.startup_done: exit on `startup_done`, but the phase "
                     "has no `startup`"}));
}

TEST(TaskCheck, EveryBuiltInEventNameIsReserved) {
  ASSERT_EQ(builtin_events().size(), 3u);  // timeout, trajectory_done, startup_done
  for (const BuiltinEvent& b : builtin_events()) {
    const std::string task = "  events:\n    - {name: " + std::string(b.name) +
                             ", context: [{feature: time_in_phase, cdf: {type: step, at: 1}}]}\n" + kValid;
    const Strings e = errors(load_task(task));
    ASSERT_EQ(e.size(), 1u) << b.name;
    EXPECT_EQ(e[0], "test.yaml:4:7: error: task.events." + std::string(b.name) + ": `" + b.name +
                        "` is a built-in event; choose another name");
    EXPECT_EQ(find_builtin_event(b.name), &b);
  }
  EXPECT_EQ(find_builtin_event("timeout_s"), nullptr);
}

TEST(TaskCheck, HardConstraintsFireEvents) {
  std::string task = kValid;
  task.replace(task.find("{timeout: B}"), 12, "{timeout: B, lim: B, j_soft: B}");
  task += "      constraints: []\n";
  task.replace(task.find("      exits: {timeout"), 0,
               "      constraints:\n"
               "        - {name: lim, type: joint_position, joint: left_j1, hard: 1.5}\n"
               "        - {name: j_soft, type: joint_position, joint: left_j1, soft: 1.4}\n");
  task.replace(task.find("      constraints: []\n"), 22, "");
  EXPECT_EQ(errors(load_task(task)), (Strings{"test.yaml:13:35: error: task.phases.A.exits.j_soft: exit on `j_soft`, but "
                                              "constraint `j_soft` has no `hard` limit, so it never fires"}));
}

TEST(TaskCheck, ConstraintLimits) {
  const auto s = load_task(R"(  phases:
    - name: Top
      type: manager
      chains: [{name: main, entry: A, phases: [A]}]
    - name: A
      outcome: success
      constraints:
        - {name: none, type: joint_position, joint: left_j1}
        - {name: wrong_order, type: joint_position, joint: left_j1, soft: 1.5, hard: 1.4}
        - {name: below, type: joint_position, joint: left_j1, soft: -1.5, hard: -1.4, below: true}
)");
  EXPECT_EQ(errors(s),
            (Strings{"test.yaml:10:11: error: task.phases.A.constraints.none: constraint `none` has neither a `soft` "
                     "nor a `hard` limit",
                     "test.yaml:11:11: error: task.phases.A.constraints.wrong_order.soft: the soft limit 1.5 must come "
                     "before the hard limit 1.4 (violated above: soft <= hard)",
                     "test.yaml:12:11: error: task.phases.A.constraints.below.soft: the soft limit -1.5 must come "
                     "before the hard limit -1.4 (violated below: soft >= hard)"}));
}

// Grasp runs chains l and r; each can reach success, only l can fail.
const std::string kNested = R"(  phases:
    - name: Top
      type: manager
      chains: [{name: main, entry: Grasp, phases: [Grasp, Done]}]
    - name: Grasp
      type: manager
      chains:
        - {name: l, entry: L, phases: [L]}
        - {name: r, entry: R, phases: [R]}
      exits: EXITS
    - {name: Done, outcome: success}
    - name: L
      timeout_s: 1
      exits: {timeout: {outcome: failure}}
      outcome: success
    - {name: R, outcome: success}
)";

std::string nested(const std::string& exits) {
  std::string t = kNested;
  t.replace(t.find("EXITS"), 5, exits);
  return t;
}

TEST(TaskCheck, ManagersExitOnTheirChainsOutcomes) {
  EXPECT_TRUE(load_task(nested("{success: Done, failure: Done}")).ok());
  EXPECT_EQ(errors(load_task(nested("{success: Done, stuck: Done}"))),
            (Strings{"test.yaml:12:30: error: task.phases.Grasp.exits.stuck: unknown exit event `stuck` (a manager "
                     "exits on declared events and on its chains' outcomes)"}));
}

TEST(TaskCheck, ManagerSuccessNeedsEveryChain) {
  std::string t = nested("{success: Done}");
  t.replace(t.find("{name: R, outcome: success}"), 27, "{name: R, outcome: failure}");
  EXPECT_EQ(errors(load_task(t)), (Strings{"test.yaml:12:15: error: task.phases.Grasp.exits.success: exit on outcome "
                                           "`success`, but chain `r` cannot reach success"}));
}

TEST(TaskCheck, UnreachablePhase) {
  std::string task = kValid;
  task.replace(task.find("[A, B]"), 6, "[A, B, C]");
  task += "    - {name: C, outcome: failure}\n";
  EXPECT_EQ(errors(load_task(task)), (Strings{"test.yaml:13:7: error: task.phases.C: phase `C` cannot be reached from "
                                              "`A`, the entry of chain `main` of `Top`"}));
}

TEST(TaskCheck, ReachableThroughExhausted) {
  std::string task = kValid;
  task.replace(task.find("[A, B]"), 6, "[A, B, C]");
  task.replace(task.find("{timeout: B}"), 12, "{timeout: {to: B, retries: 1, exhausted: C}}");
  task += "    - {name: C, outcome: failure}\n";
  const auto s = load_task(task);
  EXPECT_TRUE(s.ok()) << s.diagnostics.str();
}

TEST(TaskCheck, ActionPhaseWithoutExitsMustBeTerminal) {
  std::string task = kValid;
  task.replace(task.find("      outcome: success\n"), 23, "      description: waits forever\n");
  EXPECT_EQ(errors(load_task(task)), (Strings{"test.yaml:11:7: error: task.phases.B: phase `B` has no exits and is "
                                              "not terminal (give it `exits` or an `outcome`)"}));
}

// --- fingers ---

TEST(TaskCheck, ParallelChainsOwnDisjointFingers) {
  const auto s = load_task(R"(  phases:
    - name: Top
      type: manager
      chains:
        - {name: lchain, entry: L, phases: [L]}
        - {name: rchain, entry: R, phases: [R]}
    - {name: L, fingers: [left], outcome: success}
    - {name: R, fingers: [right, left], outcome: success}
)");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:8:11: error: task.phases.Top.chains.rchain: chains `lchain` and `rchain` of "
                                "`Top` run in parallel and both command finger `left`"}));
}

TEST(TaskCheck, FingerOwnershipThroughNestedManagers) {
  const auto s = load_task(R"(  phases:
    - name: Top
      type: manager
      chains:
        - {name: a, entry: M, phases: [M]}
        - {name: b, entry: R, phases: [R]}
    - name: M
      type: manager
      chains: [{name: inner, entry: L, phases: [L]}]
      outcome: success
    - {name: L, fingers: [right], outcome: success}
    - {name: R, fingers: [right], outcome: success}
)");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:8:11: error: task.phases.Top.chains.b: chains `a` and `b` of `Top` run in "
                                "parallel and both command finger `right`"}));
}

TEST(TaskCheck, FingersMustBeTheHands) {
  std::string task = kValid;
  task.replace(task.find("      timeout_s: 1\n"), 0, "      fingers: [thumb]\n      law: {type: relax}\n");
  EXPECT_EQ(errors(load_task(task, true)), (Strings{"test.yaml:8:7: error: task.phases.A.fingers: unknown finger `thumb` "
                                                    "(the hand's fingers are left, right)"}));
  EXPECT_TRUE(load_task(task, false).ok()) << "without a hand, finger names are not checked";
}

// A gripper's two fingers share one motor (tests/data/mimic_gripper.urdf: `right_grip` and
// both tilts mimic `grip`): two parallel chains cannot each command one of them. Known only
// with the hand; one chain commanding both fingers is fine.
TEST(TaskCheck, ParallelChainsDoNotShareAJointThroughDifferentFingers) {
  const std::string gripper = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf";
  const auto load = [&](const std::string& task, bool with_hand) {
    LoadOptions o;
    o.load_hand = with_hand;
    return load_scene_string("hand: {urdf: " + gripper + "}\ntask:\n" + task, "test.yaml", kExamples, o);
  };
  const std::string parallel = R"(  phases:
    - name: Top
      type: manager
      chains:
        - {name: lchain, entry: L, phases: [L]}
        - {name: rchain, entry: R, phases: [R]}
    - {name: L, fingers: [left], law: {type: relax}, outcome: success}
    - {name: R, fingers: [right], law: {type: relax}, outcome: success}
)";
  EXPECT_EQ(errors(load(parallel, true)),
            (Strings{"test.yaml:8:11: error: task.phases.Top.chains.rchain: chains `lchain` and `rchain` of `Top` run in "
                     "parallel and command fingers `left` and `right`, which share joint `grip` (one motor): command "
                     "both fingers from one chain, e.g. one phase with `fingers: [left, right]`"}));
  EXPECT_TRUE(load(parallel, false).ok()) << "without a hand, the fingers' joints are not known";
  const auto one_chain = load(R"(  phases:
    - name: Top
      type: manager
      chains: [{name: grip, entry: G, phases: [G]}]
    - {name: G, fingers: [left, right], law: {type: relax}, outcome: success}
)", true);
  EXPECT_TRUE(one_chain.ok()) << one_chain.diagnostics.str();
}

// --- loops ---

const std::string kLoop = R"(  phases:
    - name: Top
      type: manager
      chains: [{name: main, entry: A, phases: [A, B, C]}]
    - name: A
      timeout_s: 1
      exits: {timeout: TO_B}
    - name: B
      timeout_s: 1
      exits: {timeout: A, trajectory_done: C}
      trajectory: {type: hold}
      law: {type: relax}
    - {name: C, outcome: success}
)";

std::string loop(const std::string& a_to_b) {
  std::string t = kLoop;
  t.replace(t.find("TO_B"), 4, a_to_b);
  return t;
}

TEST(TaskCheck, LoopWithoutRetryBudget) {
  EXPECT_EQ(errors(load_task(loop("B"))),
            (Strings{"test.yaml:6:16: error: task.phases.Top.chains.main: loop without a retry budget: A -> B -> A "
                     "(give one of its exits `retries` and `exhausted`)"}));
}

TEST(TaskCheck, LoopWithRetryBudget) {
  const auto s = load_task(loop("{to: B, retries: 3, exhausted: C}"));
  EXPECT_TRUE(s.ok()) << s.diagnostics.str();
}

TEST(TaskCheck, ExhaustedArcsHaveNoBudget) {
  EXPECT_EQ(errors(load_task(loop("{to: C, retries: 3, exhausted: B}"))),
            (Strings{"test.yaml:6:16: error: task.phases.Top.chains.main: loop without a retry budget: A -> B -> A "
                     "(give one of its exits `retries` and `exhausted`)"}));
}

TEST(TaskCheck, SelfLoop) {
  std::string task = kValid;
  task.replace(task.find("{timeout: B}"), 12, "{timeout: A}");
  const auto e = errors(load_task(task));
  ASSERT_EQ(e.size(), 2u);
  EXPECT_EQ(e[1], "test.yaml:7:11: error: task.phases.Top.chains.main: loop without a retry budget: A -> A (give one of "
                  "its exits `retries` and `exhausted`)");
}

// --- task-wide references ---

TEST(TaskCheck, SafePhaseIsAnActionPhase) {
  EXPECT_EQ(errors(load_task("  safe_phase: Relax\n" + kValid)),
            (Strings{"test.yaml:3:3: error: task.safe_phase: the safe phase `Relax` does not exist"}));
  EXPECT_EQ(errors(load_task("  safe_phase: Top\n" + kValid)),
            (Strings{"test.yaml:3:3: error: task.safe_phase: the safe phase `Top` must be an action phase"}));
  EXPECT_TRUE(load_task("  safe_phase: B\n" + kValid).ok());
}

TEST(TaskCheck, EventsReferenceKnownFeatures) {
  const auto s = load_task(
      "  features: [{name: force_left, type: force_magnitude, finger: left}]\n"
      "  events:\n"
      "    - name: touch\n"
      "      sensor: [{feature: force_lft, cdf: {type: step, at: 1}}]\n" +
      kValid);
  EXPECT_EQ(errors(s), (Strings{"test.yaml:6:16: error: task.events.touch.sensor.force_lft: unknown feature "
                                "`force_lft`; did you mean `force_left`?"}));
}

TEST(TaskCheck, AlertsAreOnExitEvents) {
  std::string task = kValid;
  task.replace(task.find("      timeout_s: 1\n"), 0,
               "      law: {type: relax}\n      alerts: {timeout: {type: stop}, timeot: {type: stop}}\n");
  EXPECT_EQ(errors(load_task(task)), (Strings{"test.yaml:10:47: error: task.phases.A.alerts.timeot: alert on `timeot`, "
                                              "which is not an exit event of phase `A`; did you mean `timeout`?"}));
}

TEST(TaskCheck, DuplicateTaskNames) {
  const auto s = load_task(
      "  events:\n"
      "    - {name: e, context: [{feature: time_in_phase, cdf: {type: step, at: 1}}]}\n"
      "    - {name: e, context: [{feature: time_in_phase, cdf: {type: step, at: 2}}]}\n" +
      kValid + "    - {name: B, outcome: failure}\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:5:7: error: task.events.e: duplicate event name `e` (first declared at line 4)",
                                "test.yaml:16:7: error: task.phases.B: duplicate phase name `B` (first declared at line 14)"}));
}

TEST(TaskCheck, UnusedEventsAndFeaturesAreWarnings) {
  const auto s = load_task(
      "  features: [{name: f, type: constant, value: 1}, {name: g, type: constant, value: 2}]\n"
      "  events:\n"
      "    - {name: idle, sensor: [{feature: f, cdf: {type: step, at: 1}}]}\n" +
      kValid);
  EXPECT_TRUE(s.ok());
  EXPECT_EQ(warnings(s),
            (Strings{"test.yaml:5:7: warning: task.events.idle: event `idle` is not monitored by any phase (no exit or "
                     "alert uses it)",
                     "test.yaml:3:51: warning: task.features.g: feature `g` is not used by any event"}));
}

// --- plugins, through the registry ---

TEST(TaskCheck, PluginsAreBuiltThroughTheRegistry) {
  std::string task = kValid;
  task.replace(task.find("      timeout_s: 1\n"), 0,
               "      fingers: [left]\n"
               "      law: {type: joint_impedence, kp: 1}\n");
  task.replace(task.find("      outcome: success\n"), 0,
               "      fingers: [right]\n"
               "      law: {type: joint_impedance, kp: 1}\n"
               "      trajectory: {type: min_jerk, duration_s: 1, target: {left_j1: 0.5}}\n");
  const auto s = load_task(task, true);
  const auto e = errors(s);
  ASSERT_EQ(e.size(), 2u) << s.diagnostics.str();
  // the registry's own messages, at the plugin's place
  EXPECT_EQ(e[0].rfind("test.yaml:10:12: error: task.phases.A.law.type: unknown control law type `joint_impedence`; did "
                       "you mean `joint_impedance`?",
                       0),
            0u)
      << e[0];
  EXPECT_EQ(e[1].rfind("test.yaml:16:60: error: task.phases.B.trajectory.target.left_j1: ", 0), 0u) << e[1];

  // without a registry or without a hand nothing is built
  ASSERT_TRUE(s.hand.has_value());
  Diagnostics d;
  check_task(s.spec.task, &*s.hand, nullptr, d);
  EXPECT_FALSE(d.has_errors()) << d.str();
  check_task(s.spec.task, nullptr, &Registry::builtin(), d);
  EXPECT_FALSE(d.has_errors()) << d.str();
}

// --- tasks built in code ---

TaskSpec code_task() {
  TaskSpec t;
  t.root = "Top";
  PhaseSpec top;
  top.name = "Top";
  top.type = PhaseType::kManager;
  ChainSpec main;
  main.name = "main";
  main.entry = "A";
  main.phases = {"A"};
  top.chains.push_back(main);
  top.path = "task.phases.Top";
  PhaseSpec a;
  a.name = "A";
  a.outcome = "success";
  a.path = "task.phases.A";
  t.phases = {top, a};
  return t;
}

TEST(TaskCheck, CodeBuiltTaskIsChecked) {
  TaskSpec t = code_task();
  Diagnostics ok;
  check_task(t, nullptr, nullptr, ok);
  EXPECT_TRUE(ok.empty()) << ok.str();

  EventSpec e;
  e.name = "e";
  e.path = "task.events.e";
  e.preparatory = 0.7;
  e.commitment = 0.6;
  e.hysteresis = 0.8;
  EventTermSpec term;
  term.feature = kTimeInPhaseFeature;
  term.weight = 0.0;
  e.sensor.push_back(term);
  t.events.push_back(e);
  EventSpec bad = e;
  bad.name = "bad";
  bad.path = "task.events.bad";
  bad.preparatory = 1.5;
  bad.commitment = 0.9;
  bad.hysteresis = 0.0;
  bad.sensor.clear();
  bad.context.push_back(term);
  t.events.push_back(bad);
  ExitSpec x;
  x.event = "e";
  x.to.kind = TargetSpec::Kind::kOutcome;
  x.to.name = "failure";
  x.retries = 2;  // without `exhausted`
  t.phases[1].exits.push_back(x);
  t.phases[1].exits.back().path = "task.phases.A.exits.e";

  Diagnostics d;
  check_task(t, nullptr, nullptr, d);
  EXPECT_EQ(by_severity(d, Severity::kError),
            (Strings{"<input>: error: task.events.e.commitment: the commitment threshold 0.6 is below the preparatory "
                     "threshold 0.7",
                     "<input>: error: task.events.e.hysteresis: the hysteresis must lie in [0, preparatory] = [0, 0.7], "
                     "got 0.8",
                     "<input>: error: task.events.e.sensor.time_in_phase.weight: expected a weight > 0, got 0",
                     "<input>: error: task.events.e.sensor.time_in_phase: a sensor term of event `e` reads the built-in "
                     "feature `time_in_phase`, which is of kind context; give it to the event's context terms, or use a "
                     "sensor feature here",
                     "<input>: error: task.events.bad.preparatory: the preparatory threshold must lie in [0, 1], got 1.5",
                     "<input>: error: task.phases.A.exits.e.exhausted: an exit with `retries` needs `exhausted`: where "
                     "it leads once they are spent"}));
  EXPECT_EQ(by_severity(d, Severity::kWarning),
            (Strings{"<input>: warning: task.events.bad: event `bad` is not monitored by any phase (no exit or alert "
                     "uses it)"}));
}

TEST(Registry, ANameRegisteredTwiceIsAnErrorNotAReplacement) {
  Registry r = Registry::builtin();
  const std::string law = r.law_types().front();
  const Registry::LawType* found = r.law(law);
  ASSERT_NE(found, nullptr);
  const Registry::LawType original = *found;
  try {
    r.add_law(law, original);
    ADD_FAILURE() << "registering `" << law << "` twice was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_EQ(std::string(e.what()), "control law type `" + law + "` is registered twice");
  }
  found = r.law(law);
  ASSERT_NE(found, nullptr);
  EXPECT_EQ(found->doc, original.doc) << "the built-in type stays";
  const std::string feature = r.feature_types().front();
  const Registry::FeatureType* feature_type = r.feature(feature);
  ASSERT_NE(feature_type, nullptr);
  EXPECT_THROW(r.add_feature(feature, *feature_type), std::invalid_argument);
  // another name is a new type
  r.add_law(law + "_mine", original);
  ASSERT_NE(r.law(law + "_mine"), nullptr);
  EXPECT_EQ(r.law_types().size(), Registry::builtin().law_types().size() + 1);
}

TEST(DidYouMean, OneRuleForEverySuggestion) {
  const Strings known = {"joint_pd", "hold", "min_jerk"};
  EXPECT_EQ(did_you_mean("joint_pdd", known), "; did you mean `joint_pd`?");
  EXPECT_EQ(did_you_mean("hodl", known), "; did you mean `hold`?");  // 2 edits: at most 2
  EXPECT_EQ(did_you_mean("xyz", known), "");                          // nothing near
  EXPECT_EQ(did_you_mean("ho", {"hi"}), "; did you mean `hi`?");
  EXPECT_EQ(did_you_mean("h", {"x"}), "");                             // as many edits as letters
  EXPECT_EQ(did_you_mean("min_jrek_profile", known), "");              // 10 edits: too far
  EXPECT_EQ(did_you_mean("a", {}), "");
}

}  // namespace
}  // namespace dexphase::control
