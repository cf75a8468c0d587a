// The semantics of the phase/event core (ARCHITECTURE.md, "Semantics to get exactly
// right"), one test per rule, driven by a scripted hand: commitment and the tie rule,
// alerts and their re-arming, reset on shift, same-tick entry, timeouts, retry budgets,
// parallel sub-chains, managers inside managers, startups, constraints, the safe phase.
#include "dexphase/control/core/executive.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "support/executive_harness.hpp"
#include "support/task_builder.hpp"

namespace dexphase::testing {
namespace {

using std::chrono::nanoseconds;


// A ramp of force on one finger: 0 until t0, then rising at `rate` N/s.
ScriptedHand::TipForce ramp_from(double t0, double rate) {
  return [=](double t) { return t < t0 ? 0.0 : (t - t0) * rate; };
}

// Top -> one chain of `phases` with events a (left force) and b (right force).
TaskBuilder two_event_task(std::vector<std::string> phases, double prep = 0.5, double commit = 0.9) {
  TaskBuilder b;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.feature("fr", "{type: force_magnitude, finger: right}");
  b.event("a", prep, commit, 0.1, {term("fl", Cdf::ramp(0.0, 1.0))});
  b.event("b", prep, commit, 0.1, {term("fr", Cdf::ramp(0.0, 1.0))});
  b.manager("Top", {chain("main", "A", std::move(phases))});
  return b;
}

TEST(Event, ConfidenceIsContextProductTimesWeightedSensorSum) {
  // context: 0.5 * 0.8; sensor: weights 1 and 3 normalise to 0.25 / 0.75
  Event e("e", 0.5, 0.9, 0.05,
          {{0, 1.0, Cdf::ramp(0.0, 1.0)}, {1, 3.0, Cdf::ramp(0.0, 2.0)}},
          {{2, 1.0, Cdf::ramp(0.0, 2.0)}, {-1, 1.0, Cdf::ramp(0.0, 0.1)}});
  const std::vector<double> f = {0.4, 1.0, 1.0};
  const double expected = (0.5 * 0.8) * (0.25 * 0.4 + 0.75 * 0.5);
  EXPECT_DOUBLE_EQ(e.confidence(f, 0.08), expected);
  // a single context feature at zero rules the event out, whatever the sensors say
  EXPECT_DOUBLE_EQ(e.confidence({1.0, 2.0, 0.0}, 0.08), 0.0);
  // no sensor terms: the context product alone
  Event ctx_only("c", 0.5, 0.9, 0.05, {}, {{0, 1.0, Cdf::ramp(0.0, 1.0)}});
  EXPECT_DOUBLE_EQ(ctx_only.confidence({0.3}, 0.0), 0.3);
}

TEST(Event, RejectsThresholdsOutOfOrder) {
  EXPECT_THROW(Event("e", 0.9, 0.5, 0.05, {}, {}), std::invalid_argument);
  EXPECT_THROW(Event("e", 1.5, 1.5, 0.05, {}, {}), std::invalid_argument);
  EXPECT_THROW(Event("e", 0.5, 0.9, 0.6, {}, {}), std::invalid_argument);
  EXPECT_THROW(Event("e", 0.5, 0.9, 0.05, {{0, 0.0, Cdf::one()}}, {}), std::invalid_argument);
}

TEST(Executive, CommitsWhenConfidenceReachesCommitment) {
  TaskBuilder b = two_event_task({"A", "B", "Done"});
  b.action("A", {"left"}).exits = {exit_to("a", to_phase("B"))};
  b.action("B", {"left"}).exits = {exit_to("b", to_phase("Done"))};
  b.action("Done", {"left"}).outcome = "success";  // drop C
  Harness h(b.spec());
  h.backend.set_force(0, ramp_from(0.0105, 10.0));  // a reaches 0.9 at t = 0.1005
  h.backend.set_force(1, ramp_from(0.2005, 10.0));  // b reaches 0.9 at t = 0.2905
  h.run_to(1000);
  ASSERT_TRUE(h.exec.finished());
  EXPECT_EQ(h.exec.outcome_name(), "success");
  const auto commits = h.of_kind(RecordKind::kCommit);
  ASSERT_EQ(commits.size(), 2u);
  EXPECT_EQ(h.commits(), (std::vector<std::string>{"A -(a)-> B", "B -(b)-> Done"}));
  EXPECT_EQ(commits[0].t, at(101));  // the first tick at or over the threshold
  EXPECT_NEAR(commits[0].confidence, 0.905, 1e-9);
  EXPECT_EQ(commits[1].t, at(291));
  const auto end = h.of_kind(RecordKind::kTaskEnd);
  ASSERT_EQ(end.size(), 1u);
  EXPECT_EQ(end[0].t, at(291));  // a terminal phase ends the task in the tick it is entered
}

TEST(Executive, TieGoesToHighestConfidenceThenDeclarationOrder) {
  // both events cross in one tick; b is higher and wins though declared second
  {
    TaskBuilder b = two_event_task({"A", "B", "C"}, 0.5, 0.5);
    b.action("A", {"left"}).exits = {exit_to("a", to_phase("B")), exit_to("b", to_phase("C"))};
    b.action("B", {"left"}).outcome = "success";
    b.action("C", {"left"}).outcome = "success";
    Harness h(b.spec());
    h.backend.set_force(0, [](double t) { return t >= 0.05 ? 0.6 : 0.0; });
    h.backend.set_force(1, [](double t) { return t >= 0.05 ? 0.8 : 0.0; });
    h.run_to(200);
    EXPECT_EQ(h.commits(), (std::vector<std::string>{"A -(b)-> C"}));
    EXPECT_NEAR(h.of_kind(RecordKind::kCommit)[0].confidence, 0.8, 1e-12);
  }
  // equal confidences: the exit declared first wins
  {
    TaskBuilder b = two_event_task({"A", "B", "C"}, 0.5, 0.5);
    b.action("A", {"left"}).exits = {exit_to("b", to_phase("C")), exit_to("a", to_phase("B"))};
    b.action("B", {"left"}).outcome = "success";
    b.action("C", {"left"}).outcome = "success";
    Harness h(b.spec());
    h.backend.set_force(0, [](double t) { return t >= 0.05 ? 0.7 : 0.0; });
    h.backend.set_force(1, [](double t) { return t >= 0.05 ? 0.7 : 0.0; });
    h.run_to(200);
    EXPECT_EQ(h.commits(), (std::vector<std::string>{"A -(b)-> C"}));
  }
}

TEST(Executive, AlertFiresOnceAndRearmsOnlyBelowHysteresis) {
  TaskBuilder b = two_event_task({"A", "Done"}, 0.5, 0.95);
  b.action("A", {"left"}).exits = {exit_to("a", to_phase("Done"))};
  b.action("Done", {"left"}).outcome = "success";
  Harness h(b.spec());
  // confidence: 0 -> 0.6 (alert) -> 0.45 (below 0.5 but above 0.4: no re-arm) -> 0.6 (no
  // alert) -> 0.3 (re-arms) -> 0.6 (second alert)
  h.backend.set_force(0, [](double t) {
    if (t < 0.010) return 0.0;
    if (t < 0.020) return 0.6;
    if (t < 0.030) return 0.45;
    if (t < 0.040) return 0.6;
    if (t < 0.050) return 0.3;
    return 0.6;
  });
  h.run_to(100);
  const auto alerts = h.of_kind(RecordKind::kAlert);
  ASSERT_EQ(alerts.size(), 2u);
  EXPECT_EQ(alerts[0].t, at(10));
  EXPECT_EQ(alerts[1].t, at(50));
  EXPECT_EQ(h.event_of(alerts[0]), "a");
  EXPECT_EQ(h.name_of(alerts[0].phase), "A");
  EXPECT_TRUE(h.of_kind(RecordKind::kCommit).empty());
}

TEST(Executive, ConfidencesResetOnShiftAndAlertsRearmInTheNewPhase) {
  // A and B both monitor a; A commits on b. In B, a's alert fires again although a
  // never fell: the shift reset it.
  TaskBuilder b = two_event_task({"A", "B", "Done"}, 0.5, 0.95);
  b.action("A", {"left"}).exits = {exit_to("a", to_phase("Done")), exit_to("b", to_phase("B"))};
  b.action("B", {"left"}).exits = {exit_to("a", to_phase("Done"))};
  b.action("Done", {"left"}).outcome = "success";
  Harness h(b.spec());
  h.backend.set_force(0, [](double t) { return t >= 0.010 ? 0.6 : 0.0; });
  h.backend.set_force(1, [](double t) { return t >= 0.030 ? 1.0 : 0.0; });
  h.run_to(31);  // the commit tick (30) has run
  const Phase& B = *h.exec.task().find_phase("B");
  EXPECT_TRUE(B.active());
  EXPECT_EQ(B.exits()[0].confidence, 0.0);  // reset at entry, first evaluated next tick
  EXPECT_TRUE(B.exits()[0].armed);
  h.run_to(100);
  const auto alerts = h.of_kind(RecordKind::kAlert);
  ASSERT_EQ(alerts.size(), 3u);  // a in A, b in A (crosses 0.5 and commits), a in B
  EXPECT_EQ(h.name_of(alerts[2].phase), "B");
  EXPECT_EQ(h.event_of(alerts[2]), "a");
  EXPECT_EQ(alerts[2].t, at(31));
}

TEST(Executive, NextPhaseWritesTheCommandOfTheCommitTick) {
  TaskBuilder b = two_event_task({"A", "B"});
  b.action("A", {"left"}, "{type: joint_impedance, kp: 1.0, kd: 0.01}").exits = {exit_to("a", to_phase("B"))};
  b.action("B", {"left"}, "{type: joint_impedance, kp: 7.0, kd: 0.07}").outcome = "success";
  Harness h(b.spec());
  h.backend.set_force(0, [](double t) { return t >= 0.020 ? 1.0 : 0.0; });
  h.run_to(20);
  const int j = h.hand_model.dof_index("left_j1");
  EXPECT_DOUBLE_EQ(h.backend.last_command().kp[j], 1.0);
  h.run_to(21);  // tick 20 commits a
  ASSERT_EQ(h.of_kind(RecordKind::kCommit).size(), 1u);
  EXPECT_EQ(h.of_kind(RecordKind::kCommit)[0].t, at(20));
  EXPECT_DOUBLE_EQ(h.backend.last_command().kp[j], 7.0);  // no gap: B commanded tick 20
  EXPECT_EQ(h.backend.last_command().stamp, at(20));
}

TEST(Executive, TimeoutFiresAtItsDuration) {
  TaskBuilder b = two_event_task({"A", "Done"});
  auto& A = b.action("A", {"left"});
  A.timeout_s = 0.25;
  A.exits = {exit_to("a", to_phase("Done")), exit_to(kTimeoutEvent, to_outcome("no_contact"))};
  b.action("Done", {"left"}).outcome = "success";
  Harness h(b.spec());
  h.run_to(1000);
  ASSERT_TRUE(h.exec.finished());
  EXPECT_EQ(h.exec.outcome_name(), "no_contact");
  const auto commits = h.of_kind(RecordKind::kCommit);
  ASSERT_EQ(commits.size(), 1u);
  EXPECT_EQ(h.event_of(commits[0]), "timeout");
  EXPECT_EQ(commits[0].t, at(250));
  EXPECT_EQ(commits[0].phase_to, -1);
}

TEST(Executive, RetryBudgetBoundsALoopThenTakesExhausted) {
  // A -timeout-> B -timeout-> A, the A->B arc with a budget of 2, then [gave_up]
  TaskBuilder b = two_event_task({"A", "B"});
  auto& A = b.action("A", {"left"});
  A.timeout_s = 0.1;
  A.exits = {exit_to(kTimeoutEvent, to_phase("B"), 2, to_outcome("gave_up"))};
  auto& B = b.action("B", {"left"});
  B.timeout_s = 0.05;
  B.exits = {exit_to(kTimeoutEvent, to_phase("A"))};
  Harness h(b.spec());
  h.run_to(5000);
  ASSERT_TRUE(h.exec.finished());
  EXPECT_EQ(h.exec.outcome_name(), "gave_up");
  EXPECT_EQ(h.commits(), (std::vector<std::string>{"A -(timeout)-> B", "B -(timeout)-> A", "A -(timeout)-> B",
                                                   "B -(timeout)-> A", "A -(timeout)-> [gave_up]"}));
  EXPECT_EQ(h.of_kind(RecordKind::kBudgetSpent).size(), 1u);
  EXPECT_EQ(h.of_kind(RecordKind::kTaskEnd)[0].t, at(100 + 50 + 100 + 50 + 100));
}

// Top -> [Acquire (left chain || right chain) -> Lift -> Done]
TaskBuilder acquire_task() {
  TaskBuilder b;
  b.feature("fl", "{type: force_magnitude, finger: left}");
  b.feature("fr", "{type: force_magnitude, finger: right}");
  b.event("contact_l", 0.5, 0.9, 0.1, {term("fl", Cdf::ramp(0.0, 1.0))});
  b.event("contact_r", 0.5, 0.9, 0.1, {term("fr", Cdf::ramp(0.0, 1.0))});
  b.manager("Top", {chain("main", "Acquire", {"Acquire", "Lift", "Done"})});
  auto& acq = b.manager("Acquire", {chain("left", "ExtendL", {"ExtendL", "HoldL"}),
                                    chain("right", "ExtendR", {"ExtendR", "HoldR"})});
  acq.exits = {exit_to("success", to_phase("Lift"))};
  auto& el = b.action("ExtendL", {"left"});
  el.timeout_s = 0.5;
  el.exits = {exit_to("contact_l", to_phase("HoldL")), exit_to(kTimeoutEvent, to_outcome("no_contact"))};
  b.action("HoldL", {"left"}).outcome = "success";
  auto& er = b.action("ExtendR", {"right"});
  er.timeout_s = 0.5;
  er.exits = {exit_to("contact_r", to_phase("HoldR")), exit_to(kTimeoutEvent, to_outcome("no_contact"))};
  b.action("HoldR", {"right"}).outcome = "success";
  auto& lift = b.action("Lift", {"left", "right"});
  lift.timeout_s = 0.2;
  lift.exits = {exit_to(kTimeoutEvent, to_phase("Done"))};
  b.action("Done", {"left", "right"}).outcome = "success";
  return b;
}

TEST(Executive, ParallelChainsAllSucceedBeforeTheManagerEnds) {
  TaskBuilder b = acquire_task();
  Harness h(b.spec());
  h.backend.set_force(0, [](double t) { return t >= 0.100 ? 1.0 : 0.0; });
  h.backend.set_force(1, [](double t) { return t >= 0.300 ? 1.0 : 0.0; });
  h.run_to(150);
  // the left chain has succeeded and its terminal phase keeps commanding the finger
  EXPECT_TRUE(h.exec.task().find_phase("HoldL")->active());
  EXPECT_TRUE(h.exec.task().find_phase("ExtendR")->active());
  h.run_to(5000);
  EXPECT_EQ(h.exec.outcome_name(), "success");
  EXPECT_EQ(h.commits(), (std::vector<std::string>{"ExtendL -(contact_l)-> HoldL", "ExtendR -(contact_r)-> HoldR",
                                                   "Acquire -(success)-> Lift", "Lift -(timeout)-> Done"}));
  const auto commits = h.of_kind(RecordKind::kCommit);
  EXPECT_EQ(commits[2].t, at(300));  // the manager ends in the tick its last chain succeeds
  EXPECT_EQ(commits[3].t, at(500));
}

TEST(Executive, ParallelChainsEndingInDifferentOutcomes) {
  // left succeeds, right times out: the manager ends with no_contact at once, which
  // Acquire does not map, so it propagates and ends Top's chain (the task's outcome)
  TaskBuilder b = acquire_task();
  Harness h(b.spec());
  h.backend.set_force(0, [](double t) { return t >= 0.100 ? 1.0 : 0.0; });
  h.run_to(5000);
  ASSERT_TRUE(h.exec.finished());
  EXPECT_EQ(h.exec.outcome_name(), "no_contact");
  EXPECT_EQ(h.commits(), (std::vector<std::string>{"ExtendL -(contact_l)-> HoldL",
                                                   "ExtendR -(timeout)-> [no_contact]",
                                                   "Acquire -(no_contact)-> [no_contact]"}));
  EXPECT_EQ(h.of_kind(RecordKind::kTaskEnd)[0].t, at(500));
  EXPECT_FALSE(h.exec.task().find_phase("HoldL")->active());  // halted with its manager
}

TEST(Executive, CommittedConfidenceIsKeptAfterThePhaseExited) {
  // the exits' confidences reset when the phase leaves; the commitment stays with it
  TaskBuilder b = two_event_task({"A", "B", "Done"});
  b.action("A", {"left"}).exits = {exit_to("a", to_phase("B"))};
  b.action("B", {"left"}).exits = {exit_to("b", to_phase("Done"))};
  b.action("Done", {"left"}).outcome = "success";
  Harness h(b.spec());
  h.backend.set_force(0, ramp_from(0.0105, 10.0));  // a reaches 0.9 at t = 0.1005
  h.run_to(150);
  const Phase& a = *h.exec.task().find_phase("A");
  ASSERT_FALSE(a.active());
  for (const Exit& e : a.exits()) EXPECT_EQ(e.confidence, 0.0);
  EXPECT_EQ(a.committed().event, h.exec.task().event_index("a"));
  EXPECT_NEAR(a.committed().confidence, 0.905, 1e-9);
  EXPECT_EQ(a.committed().confidence, h.of_kind(RecordKind::kCommit)[0].confidence);
  EXPECT_EQ(a.committed().t, at(101));
  EXPECT_EQ(a.committed().count, 1u);
  // B has not committed: nothing kept
  const Phase& bp = *h.exec.task().find_phase("B");
  EXPECT_FALSE(bp.committed().event.is_valid());
  EXPECT_EQ(bp.committed().count, 0u);
}

TEST(Executive, ManagerKeepsTheOutcomeItCommittedWith) {
  // an unmapped outcome leaves the manager by its outcome's event, with confidence 1
  TaskBuilder b = acquire_task();
  Harness h(b.spec());
  h.backend.set_force(0, [](double t) { return t >= 0.100 ? 1.0 : 0.0; });
  h.run_to(5000);
  ASSERT_EQ(h.exec.outcome_name(), "no_contact");
  const Phase& acquire = *h.exec.task().find_phase("Acquire");
  EXPECT_FALSE(acquire.active());
  EXPECT_EQ(acquire.committed().event, h.exec.task().event_index("no_contact"));
  EXPECT_EQ(acquire.committed().confidence, 1.0);
  EXPECT_EQ(acquire.committed().t, at(500));
}

// The manager's outcome rule, asserted in one place: a parallel manager ends with success
// only when every sub-chain has succeeded, and at once with the first other outcome.
TEST(ManagerPhase, ParallelChainsMustAllSucceedAndOneFailureFailsTheManager) {
  const HandModel& hand = two_finger_hand();
  ScriptedHand backend(hand);
  DataManager dm(hand, backend.layout(), kDt, Eigen::Vector3d(0.0, 0.0, -9.81));
  HandCommand cmd;
  cmd.resize(hand.dof());
  TickContext ctx{nanoseconds(0), dm, cmd, nullptr};

  const OutcomeIndex success(0), failure(1);
  ManagerPhase m("M", "M", PhaseIndex(0), success);
  m.set_outcome_events({EventIndex(7), EventIndex(8)});
  Exit on_success;  // M maps success, not failure
  on_success.source = Exit::Source::kOutcome;
  on_success.outcome = success;
  on_success.to.outcome = success;
  m.add_exit(on_success);

  // left: RunL -> DoneL (success); right: RunR -> DoneR (success) or FailR (failure)
  Phase run_l("RunL", "M/RunL", PhaseType::kAction, PhaseIndex(1));
  Phase done_l("DoneL", "M/DoneL", PhaseType::kAction, PhaseIndex(2));
  Phase run_r("RunR", "M/RunR", PhaseType::kAction, PhaseIndex(3));
  Phase done_r("DoneR", "M/DoneR", PhaseType::kAction, PhaseIndex(4));
  Phase fail_r("FailR", "M/FailR", PhaseType::kAction, PhaseIndex(5));
  done_l.set_outcome(success);
  done_r.set_outcome(success);
  fail_r.set_outcome(failure);
  auto arc = [](EventIndex event, Phase& to) {
    Exit e;
    e.event_name = event;
    e.to.phase = &to;
    return e;
  };
  run_l.add_exit(arc(EventIndex(0), done_l));
  run_r.add_exit(arc(EventIndex(1), done_r));
  run_r.add_exit(arc(EventIndex(2), fail_r));
  Chain left("left", &m, 0), right("right", &m, 1);
  for (Phase* p : {&run_l, &done_l}) left.add_phase(p);
  for (Phase* p : {&run_r, &done_r, &fail_r}) right.add_phase(p);
  left.set_entry(&run_l);
  right.set_entry(&run_r);
  m.add_chain(&left);
  m.add_chain(&right);

  // both succeed: no result until the second one has
  m.enter(ctx, nullptr);
  EXPECT_FALSE(m.result().is_valid());
  EXPECT_EQ(m.outcome_exit(), nullptr);
  left.commit(ctx, run_l.exits()[0], 1.0);
  EXPECT_EQ(left.outcome(), success);
  EXPECT_FALSE(m.result().is_valid());  // one chain's success is not the manager's
  EXPECT_EQ(m.outcome_exit(), nullptr);
  right.commit(ctx, run_r.exits()[0], 1.0);
  EXPECT_EQ(m.result(), success);
  EXPECT_EQ(m.outcome_exit(), &m.exits()[0]);  // the exit that maps it
  m.exit(ctx);

  // one fails while the other still runs: the manager fails at once
  m.enter(ctx, nullptr);
  EXPECT_FALSE(m.result().is_valid());
  right.commit(ctx, run_r.exits()[1], 1.0);
  EXPECT_TRUE(run_l.active());
  EXPECT_EQ(m.result(), failure);
  const Exit* out = m.outcome_exit();
  ASSERT_NE(out, nullptr);
  // failure is not mapped: it ends M's own chain with failure, by failure's event
  EXPECT_EQ(out->source, Exit::Source::kOutcome);
  EXPECT_EQ(out->outcome, failure);
  EXPECT_EQ(out->to.phase, nullptr);
  EXPECT_EQ(out->to.outcome, failure);
  EXPECT_EQ(out->event_name, EventIndex(8));
  // the other chain's later success does not undo it
  left.commit(ctx, run_l.exits()[0], 1.0);
  EXPECT_EQ(m.result(), failure);
  m.exit(ctx);
  EXPECT_FALSE(run_l.active());
  EXPECT_FALSE(fail_r.active());
}

TEST(Executive, ManagerInsideManagerMapsOutcomesToItsExits) {
  // Acquire maps no_contact to a recovery phase of Top's chain
  TaskBuilder b = acquire_task();
  b.phase("Top").chains[0].phases.push_back("Recover");
  b.phase("Acquire").exits.push_back(exit_to("no_contact", to_phase("Recover")));
  auto& rec = b.action("Recover", {"left", "right"});
  rec.timeout_s = 0.1;
  rec.exits = {exit_to(kTimeoutEvent, to_phase("Acquire"), 1, to_outcome("failure"))};
  Harness h(b.spec());
  h.run_to(5000);
  ASSERT_TRUE(h.exec.finished());
  EXPECT_EQ(h.exec.outcome_name(), "failure");
  // both fingers time out in the same tick: the first chain in declaration order decides
  EXPECT_EQ(h.commits(), (std::vector<std::string>{
                             "ExtendL -(timeout)-> [no_contact]", "ExtendR -(timeout)-> [no_contact]",
                             "Acquire -(no_contact)-> Recover", "Recover -(timeout)-> Acquire",
                             "ExtendL -(timeout)-> [no_contact]", "ExtendR -(timeout)-> [no_contact]",
                             "Acquire -(no_contact)-> Recover", "Recover -(timeout)-> [failure]"}));
  // the phase paths name the hierarchy
  EXPECT_EQ(h.exec.task().find_phase("ExtendL")->path(), "Top/Acquire/ExtendL");
}

TEST(Executive, StartupActionRunsForItsDurationThenTheTrajectory) {
  TaskBuilder b = two_event_task({"A", "Done"});
  auto& A = b.action("A", {"left"});
  A.startup = plugin("{type: hold, duration_s: 0.05}");
  A.trajectory = plugin("{type: min_jerk, duration_s: 0.1, target: {left_j1: 0.4}}");
  A.exits = {exit_to(kTrajectoryDoneEvent, to_phase("Done"))};
  b.action("Done", {"left"}).outcome = "success";
  Harness h(b.spec());
  const int j = h.hand_model.dof_index("left_j1");
  h.run_to(40);
  EXPECT_DOUBLE_EQ(h.backend.last_command().q_des[j], 0.0);  // held during startup
  h.run_to(1000);
  const auto startups = h.of_kind(RecordKind::kStartupEnd);
  ASSERT_EQ(startups.size(), 1u);
  EXPECT_EQ(startups[0].t, at(50));
  const auto commits = h.of_kind(RecordKind::kCommit);
  ASSERT_EQ(commits.size(), 1u);
  EXPECT_EQ(h.event_of(commits[0]), "trajectory_done");
  EXPECT_EQ(commits[0].t, at(151));  // done at 150, committed on the next evaluation
  EXPECT_NEAR(h.backend.last_command().q_des[j], 0.4, 1e-12);  // Done continues A's setpoint
}

TEST(Executive, SoftConstraintHoldsWithoutShiftHardConstraintShifts) {
  TaskBuilder b = two_event_task({"A", "Done"});
  auto& A = b.action("A", {"left"});
  A.trajectory = plugin("{type: constant_velocity, velocity: {left_j1: 1.0}}");
  ConstraintSpec c;
  c.name = "squeeze";
  c.impl = plugin("{type: feature, feature: fl}");
  c.soft = 2.0;
  c.hard = 5.0;
  c.event = "squeeze";
  c.reaction = "hold";  // this test is about hold; back_off (the default) has its own tests
  c.path = "task.phases.A.constraints.squeeze";
  A.constraints = {c};
  A.exits = {exit_to("squeeze", to_phase("Done"))};
  b.action("Done", {"left"}).outcome = "success";
  Harness h(b.spec());
  const int j = h.hand_model.dof_index("left_j1");
  // force 3 N (soft) from 0.1 s to 0.2 s, then 6 N (hard) from 0.3 s
  h.backend.set_force(0, [](double t) { return t >= 0.3 ? 6.0 : (t >= 0.1 && t < 0.2 ? 3.0 : 0.0); });
  h.run_to(100);
  const double before = h.backend.last_command().q_des[j];
  h.run_to(200);
  EXPECT_NEAR(h.backend.last_command().q_des[j], before, 1.1e-3);  // held: the setpoint stopped advancing
  EXPECT_TRUE(h.exec.task().find_phase("A")->active());           // no shift for soft
  h.run_to(1000);
  const auto v = h.of_kind(RecordKind::kViolation);
  ASSERT_EQ(v.size(), 3u);  // soft at 0.1; soft and hard together at 0.3
  EXPECT_FALSE(v[0].hard);
  EXPECT_EQ(v[0].t, at(100));
  EXPECT_DOUBLE_EQ(v[0].value, 3.0);
  EXPECT_DOUBLE_EQ(v[0].limit, 2.0);
  EXPECT_FALSE(v[1].hard);
  EXPECT_EQ(v[1].t, at(300));
  EXPECT_TRUE(v[2].hard);
  EXPECT_EQ(v[2].t, at(300));
  EXPECT_DOUBLE_EQ(v[2].value, 6.0);
  EXPECT_DOUBLE_EQ(v[2].limit, 5.0);
  EXPECT_EQ(h.exec.task().event_name(v[2].event), "squeeze");
  EXPECT_EQ(h.commits(), (std::vector<std::string>{"A -(squeeze)-> Done"}));
  EXPECT_EQ(h.of_kind(RecordKind::kCommit)[0].t, at(300));
}

TEST(Executive, SafePhaseReplacesTheTreeAndRecordsWhy) {
  TaskBuilder b = acquire_task();
  b.action("Relax", {"left", "right"}, "{type: relax}");
  b.spec().safe_phase = "Relax";
  Harness h(b.spec());
  h.run_to(50);
  h.exec.enter_safe_phase(at(50), "operator stop");
  for (int i = 0; i < 10; ++i) h.step();  // the safe phase keeps commanding
  EXPECT_EQ(h.exec.status(), Executive::Status::kSafe);
  EXPECT_EQ(h.exec.outcome_name(), "aborted");
  EXPECT_STREQ(h.exec.safe_reason(), "operator stop");
  EXPECT_TRUE(h.exec.task().find_phase("Relax")->active());
  EXPECT_FALSE(h.exec.task().find_phase("ExtendL")->active());
  EXPECT_DOUBLE_EQ(h.backend.last_command().kp.maxCoeff(), 0.0);
  EXPECT_EQ(h.of_kind(RecordKind::kSafePhase).size(), 1u);
}

}  // namespace
}  // namespace dexphase::testing
