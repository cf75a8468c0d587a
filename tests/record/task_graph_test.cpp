// task_to_dot: the Figure 1 notation, checked on exact DOT text.
#include "dexphase/record/task_graph.hpp"

#include <gtest/gtest.h>

#include <string>

namespace dexphase::control {
namespace {

using namespace record;  // the task graph writer

TargetSpec phase(const std::string& name) { return {TargetSpec::Kind::kPhase, name, {}}; }
TargetSpec outcome(const std::string& name) { return {TargetSpec::Kind::kOutcome, name, {}}; }

ExitSpec exit_to(const std::string& event, TargetSpec to) {
  ExitSpec e;
  e.event = event;
  e.to = std::move(to);
  return e;
}

PhaseSpec action(const std::string& name, std::vector<ExitSpec> exits, const std::string& outcome_name = "") {
  PhaseSpec p;
  p.name = name;
  p.type = PhaseType::kAction;
  p.exits = std::move(exits);
  p.outcome = outcome_name;
  return p;
}

ChainSpec chain(const std::string& name, std::vector<std::string> phases) {
  ChainSpec c;
  c.name = name;
  c.entry = phases.front();
  c.phases = std::move(phases);
  return c;
}

PhaseSpec manager(const std::string& name, std::vector<ChainSpec> chains, std::vector<ExitSpec> exits) {
  PhaseSpec p;
  p.name = name;
  p.type = PhaseType::kManager;
  p.chains = std::move(chains);
  p.exits = std::move(exits);
  return p;
}

// Acquire (two parallel finger chains) -> Lift -> Done, with a stripped-object loop back
// to Acquire that has a retry budget: the shape of the paper's Figure 1.
TaskSpec acquire_lift() {
  TaskSpec t;
  t.root = "Top";
  ExitSpec slip = exit_to("slip", phase("Acquire"));
  slip.retries = 2;
  slip.exhausted = outcome("dropped");
  t.phases = {
      manager("Top", {chain("main", {"Acquire", "Lift", "Done"})}, {}),
      manager("Acquire", {chain("left", {"ApproachL", "HoldL"}), chain("right", {"ApproachR", "HoldR"})},
              {exit_to("success", phase("Lift")), exit_to("timeout", outcome("no_contact"))}),
      action("ApproachL", {exit_to("contact_left", phase("HoldL")), exit_to("timeout", outcome("timeout"))}),
      action("HoldL", {}, "success"),
      action("ApproachR", {exit_to("contact_right", phase("HoldR"))}),
      action("HoldR", {}, "success"),
      action("Lift", {slip, exit_to("lifted", phase("Done"))}),
      action("Done", {}, "success"),
  };
  return t;
}

bool has(const std::string& dot, const std::string& part) { return dot.find(part) != std::string::npos; }

TEST(TaskGraph, HeaderIsCompoundDigraph) {
  const std::string dot = task_to_dot(acquire_lift());
  EXPECT_EQ(dot.rfind("digraph task {\n", 0), 0u) << dot;
  EXPECT_TRUE(has(dot, "  compound=true;\n")) << dot;
  EXPECT_EQ(dot.substr(dot.size() - 2), "}\n");
}

TEST(TaskGraph, ManagersAreBoxesAroundTheirParallelChains) {
  const std::string dot = task_to_dot(acquire_lift());
  EXPECT_TRUE(has(dot, "  subgraph cluster_Top {\n    label=\"Top\";\n    style=solid;")) << dot;
  EXPECT_TRUE(has(dot, "    subgraph cluster_Top__main {\n      label=\"main\";\n      style=dashed;")) << dot;
  // Acquire sits in Top's chain; its two finger chains are side-by-side boxes inside it
  EXPECT_TRUE(has(dot, "      subgraph cluster_Acquire {\n        label=\"Acquire\";")) << dot;
  EXPECT_TRUE(has(dot, "        subgraph cluster_Acquire__left {\n")) << dot;
  EXPECT_TRUE(has(dot, "        subgraph cluster_Acquire__right {\n")) << dot;
  EXPECT_LT(dot.find("cluster_Acquire__left"), dot.find("cluster_Acquire__right"));
  // the invisible anchors that carry the box's arcs in and out
  EXPECT_TRUE(has(dot, "        Acquire [shape=point, style=invis, width=0, height=0, label=\"\"];\n")) << dot;
  EXPECT_TRUE(has(dot, "        Acquire__out [shape=point, style=invis, width=0, height=0, label=\"\"];\n")) << dot;
}

TEST(TaskGraph, ActionPhasesAreCirclesAndTerminalsDoubleCircles) {
  const std::string dot = task_to_dot(acquire_lift());
  EXPECT_TRUE(has(dot, "          ApproachL [shape=circle, label=\"ApproachL\"];\n")) << dot;
  EXPECT_TRUE(has(dot, "          HoldL [shape=doublecircle, label=\"HoldL\\n(success)\"];\n")) << dot;
  EXPECT_TRUE(has(dot, "      Lift [shape=circle, label=\"Lift\"];\n")) << dot;
  EXPECT_TRUE(has(dot, "      Done [shape=doublecircle, label=\"Done\\n(success)\"];\n")) << dot;
}

TEST(TaskGraph, EventsAreLabelledArcs) {
  const std::string dot = task_to_dot(acquire_lift());
  EXPECT_TRUE(has(dot, "  ApproachL -> HoldL [label=\"contact_left\"];\n")) << dot;
  EXPECT_TRUE(has(dot, "  Lift -> Done [label=\"lifted\"];\n")) << dot;
  // into a manager: clipped at its box
  EXPECT_TRUE(has(dot, "  Lift -> Acquire [label=\"slip (x 2)\", lhead=cluster_Acquire];\n")) << dot;
  // the arc taken once the budget is spent
  EXPECT_TRUE(has(dot, "  Lift -> Top__main__outcome__dropped [label=\"slip (exhausted)\", style=dashed];\n"))
      << dot;
}

TEST(TaskGraph, ManagerExitsLeaveFromTheBox) {
  const std::string dot = task_to_dot(acquire_lift());
  EXPECT_TRUE(has(dot, "  Acquire__out -> Lift [label=\"success\", ltail=cluster_Acquire];\n")) << dot;
  EXPECT_TRUE(
      has(dot, "  Acquire__out -> Top__main__outcome__no_contact [label=\"timeout\", ltail=cluster_Acquire];\n"))
      << dot;
  // the out anchor is laid out after the sinks of every sub-chain
  EXPECT_TRUE(has(dot, "  HoldL -> Acquire__out [style=invis];\n")) << dot;
  EXPECT_TRUE(has(dot, "  HoldR -> Acquire__out [style=invis];\n")) << dot;
  EXPECT_TRUE(has(dot, "  Acquire__left__outcome__timeout -> Acquire__out [style=invis];\n")) << dot;
  EXPECT_FALSE(has(dot, "  ApproachL -> Acquire__out")) << dot;
}

TEST(TaskGraph, OutcomesAndEntriesSitInTheirChain) {
  const std::string dot = task_to_dot(acquire_lift());
  // ApproachL's timeout ends the left chain: a small node inside cluster_Acquire__left
  const std::string outcome_node =
      "          Acquire__left__outcome__timeout [shape=plaintext, fontsize=9, width=0, height=0, "
      "label=\"timeout\"];\n";
  ASSERT_TRUE(has(dot, outcome_node)) << dot;
  EXPECT_LT(dot.find("subgraph cluster_Acquire__left"), dot.find(outcome_node));
  EXPECT_GT(dot.find("subgraph cluster_Acquire__right"), dot.find(outcome_node));
  EXPECT_TRUE(has(dot, "  ApproachL -> Acquire__left__outcome__timeout [label=\"timeout\"];\n")) << dot;
  // every chain has an entry marker; an entry that is a manager is reached at its box
  EXPECT_TRUE(has(dot, "          Acquire__left__entry [shape=point, width=0.08, label=\"\"];\n")) << dot;
  EXPECT_TRUE(has(dot, "  Acquire__left__entry -> ApproachL;\n")) << dot;
  EXPECT_TRUE(has(dot, "  Top__main__entry -> Acquire [lhead=cluster_Acquire];\n")) << dot;
}

TEST(TaskGraph, IsDeterministic) { EXPECT_EQ(task_to_dot(acquire_lift()), task_to_dot(acquire_lift())); }

TEST(TaskGraph, MalformedTasksStillDraw) {
  TaskSpec t = acquire_lift();
  t.phases[6].exits.push_back(exit_to("oops", phase("Nowhere")));  // Lift -> unknown
  t.phases.push_back(action("Orphan", {exit_to("go", phase("Lift"))}));
  t.phases.push_back(action("odd name", {}));
  const std::string dot = task_to_dot(t);
  EXPECT_TRUE(has(dot, "  Nowhere [shape=circle, style=dashed, label=\"Nowhere\\n(unknown)\"];\n")) << dot;
  EXPECT_TRUE(has(dot, "  Lift -> Nowhere [label=\"oops\"];\n")) << dot;
  // a phase in no chain is drawn outside the root's box
  EXPECT_TRUE(has(dot, "\n  Orphan [shape=circle, label=\"Orphan\"];\n")) << dot;
  // names that are not dot IDs are quoted and escaped
  EXPECT_TRUE(has(dot, "  \"odd name\" [shape=circle, label=\"odd name\"];\n")) << dot;
}

TEST(TaskGraph, ManagerContainingItselfIsDrawnOnce) {
  TaskSpec t;
  t.root = "Top";
  t.phases = {manager("Top", {chain("main", {"Top", "A"})}, {}), action("A", {exit_to("again", phase("Top"))})};
  const std::string dot = task_to_dot(t);
  EXPECT_EQ(dot.find("subgraph cluster_Top {"), dot.rfind("subgraph cluster_Top {")) << dot;
  // an arc from inside a box to the box itself is not clipped (dot would refuse it)
  EXPECT_TRUE(has(dot, "  A -> Top [label=\"again\"];\n")) << dot;
}

}  // namespace
}  // namespace dexphase::control
