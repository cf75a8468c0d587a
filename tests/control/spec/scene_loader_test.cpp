// The scene loader: the example scenes load with every field right; each kind of error
// gives its exact message at its exact line and column; --set overrides; all errors of
// a file are reported at once.
#include "dexphase/control/spec/scene_loader.hpp"
#include "dexphase/control/model/world_triggers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace dexphase::control {
namespace {

const std::string kScenes = DEXPHASE_SCENES_DIR;
const std::string kExamples = kScenes + "/examples";

LoadOptions without_hand() {
  LoadOptions o;
  o.load_hand = false;
  return o;
}

LoadedScene load(const std::string& text, LoadOptions options = without_hand()) {
  return load_scene_string(text, "test.yaml", kExamples, options);
}

std::vector<std::string> errors(const LoadedScene& s) {
  std::vector<std::string> out;
  for (const auto& d : s.diagnostics.items())
    if (d.severity == Severity::kError) out.push_back(d.str());
  return out;
}

std::vector<std::string> warnings(const LoadedScene& s) {
  std::vector<std::string> out;
  for (const auto& d : s.diagnostics.items())
    if (d.severity == Severity::kWarning) out.push_back(d.str());
  return out;
}

using Strings = std::vector<std::string>;

// A valid scene of 11 lines. Appending "  key: ..." adds to the task section; appending
// "key: ..." adds a top-level section, from line 12 on.
const std::string kBase = R"(hand: {urdf: ../hands/two_finger.urdf}
task:
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A]}
    - name: A
      fingers: [left]
      law: {type: relax}
      outcome: success
)";

const ExitSpec* find_exit(const PhaseSpec& p, const std::string& event) {
  for (const auto& e : p.exits)
    if (e.event == event) return &e;
  return nullptr;
}

// --- the examples ---

TEST(SceneLoader, BaseIsValid) {
  const auto s = load(kBase);
  EXPECT_TRUE(s.diagnostics.empty()) << s.diagnostics.str();
  EXPECT_TRUE(warnings(s).empty());
  EXPECT_EQ(s.spec.name, "test");  // the stem of the source name
  EXPECT_EQ(s.spec.hand.urdf, kScenes + "/hands/two_finger.urdf");
  EXPECT_EQ(s.spec.file, "");
}

TEST(SceneLoader, MinimalExampleLoadsEveryField) {
  const auto s = load_scene_file(kExamples + "/two_finger_grasp.yaml");
  ASSERT_TRUE(s.diagnostics.empty()) << s.diagnostics.str();
  ASSERT_TRUE(s.hand.has_value());
  EXPECT_EQ(s.hand->fingers().size(), 2u);
  const SceneSpec& sc = s.spec;
  EXPECT_EQ(sc.file, kExamples + "/two_finger_grasp.yaml");
  EXPECT_EQ(sc.name, "two_finger_grasp");
  EXPECT_EQ(sc.duration_s, 8.0);
  EXPECT_EQ(sc.hand.urdf, kScenes + "/hands/two_finger.urdf");
  EXPECT_EQ(sc.hand.base.position, Eigen::Vector3d(0, 0, 0.14));
  ASSERT_EQ(sc.hand.initial_q.size(), 4u);
  EXPECT_EQ(sc.hand.initial_q[0], (std::pair<std::string, double>("left_j1", -0.1)));
  EXPECT_EQ(sc.hand.initial_q[3], (std::pair<std::string, double>("right_j2", 0.1)));
  ASSERT_EQ(sc.objects.size(), 1u);
  EXPECT_EQ(sc.objects[0].name, "object");
  EXPECT_EQ(sc.objects[0].path, "objects.object");
  EXPECT_EQ(sc.objects[0].shape.type, Shape::Type::kBox);
  EXPECT_EQ(sc.objects[0].shape.size_m, Eigen::Vector3d(0.04, 0.04, 0.04));
  EXPECT_EQ(sc.objects[0].mass, 0.075);
  EXPECT_FALSE(sc.objects[0].contact.has_value());
  EXPECT_TRUE(sc.table.present);
  EXPECT_EQ(sc.physics.rate_hz, 1000.0);
  EXPECT_EQ(sc.physics.seed, 1u);

  const TaskSpec& t = sc.task;
  EXPECT_EQ(t.root, "Top");
  EXPECT_EQ(t.safe_phase, "Relax");
  EXPECT_EQ(t.control_rate_hz, 1000.0);
  ASSERT_EQ(t.features.size(), 2u);
  EXPECT_EQ(t.features[1].name, "force_right");
  EXPECT_EQ(t.features[1].impl.type, "force_magnitude");
  EXPECT_EQ(t.features[1].impl.params["finger"].as<std::string>(), "right");
  EXPECT_EQ(t.features[1].path, "task.features.force_right");
  ASSERT_EQ(t.events.size(), 2u);
  const EventSpec& ev = t.events[0];
  EXPECT_EQ(ev.name, "contact_left");
  EXPECT_EQ(ev.preparatory, 0.4);
  EXPECT_EQ(ev.commitment, 0.8);
  EXPECT_EQ(ev.hysteresis, 0.05);
  ASSERT_EQ(ev.sensor.size(), 1u);
  EXPECT_EQ(ev.sensor[0].feature, "force_left");
  EXPECT_EQ(ev.sensor[0].cdf.family(), Cdf::Family::kRamp);
  EXPECT_DOUBLE_EQ(ev.sensor[0].cdf(0.175), 0.5);
  EXPECT_EQ(ev.sensor[0].path, "task.events.contact_left.sensor.force_left");
  ASSERT_EQ(ev.context.size(), 1u);
  EXPECT_EQ(ev.context[0].feature, "time_in_phase");
  EXPECT_EQ(ev.context[0].cdf.family(), Cdf::Family::kStep);

  ASSERT_EQ(t.phases.size(), 10u);
  const PhaseSpec* grasp = t.find_phase("Grasp");
  ASSERT_NE(grasp, nullptr);
  EXPECT_EQ(grasp->type, PhaseType::kManager);
  ASSERT_EQ(grasp->chains.size(), 2u);
  EXPECT_EQ(grasp->chains[1].name, "right");
  EXPECT_EQ(grasp->chains[1].entry, "CloseR");
  EXPECT_EQ(grasp->chains[1].phases, (Strings{"CloseR", "ReopenR", "TouchR"}));
  EXPECT_EQ(grasp->chains[1].path, "task.phases.Grasp.chains.right");

  const PhaseSpec* close = t.find_phase("CloseL");
  ASSERT_NE(close, nullptr);
  EXPECT_EQ(close->type, PhaseType::kAction);
  EXPECT_EQ(close->fingers, (Strings{"left"}));
  EXPECT_EQ(close->law.type, "joint_impedance");
  EXPECT_EQ(close->law.path, "task.phases.CloseL.law");
  EXPECT_EQ(close->trajectory.type, "min_jerk");
  EXPECT_FALSE(close->startup.present());
  ASSERT_EQ(close->alerts.size(), 1u);
  EXPECT_EQ(close->alerts[0].first, "contact_left");
  EXPECT_EQ(close->alerts[0].second.type, "slow_down");
  ASSERT_TRUE(close->timeout_s.has_value());
  EXPECT_EQ(*close->timeout_s, 2.0);
  // exits keep their declaration order: the tie-break order
  ASSERT_EQ(close->exits.size(), 2u);
  EXPECT_EQ(close->exits[0].event, "contact_left");
  EXPECT_EQ(close->exits[0].to.kind, TargetSpec::Kind::kPhase);
  EXPECT_EQ(close->exits[0].to.name, "TouchL");
  EXPECT_EQ(close->exits[0].retries, -1);
  EXPECT_EQ(close->exits[1].event, "timeout");
  EXPECT_EQ(close->exits[1].to.name, "ReopenL");
  EXPECT_EQ(close->exits[1].retries, 2);
  EXPECT_EQ(close->exits[1].exhausted.kind, TargetSpec::Kind::kOutcome);
  EXPECT_EQ(close->exits[1].exhausted.name, "failure");
  EXPECT_EQ(close->exits[1].path, "task.phases.CloseL.exits.timeout");
  EXPECT_EQ(close->loc.str(), kExamples + "/two_finger_grasp.yaml:57:7");
}


TEST(SceneLoader, FullExampleLoadsEveryField) {
  const auto s = load_scene_file(kExamples + "/full_scene.yaml");
  ASSERT_TRUE(s.diagnostics.empty()) << s.diagnostics.str();
  const SceneSpec& sc = s.spec;
  EXPECT_EQ(sc.name, "every_key");
  EXPECT_EQ(sc.duration_s, 12.5);

  // hand
  const HandSpec& h = sc.hand;
  EXPECT_EQ(h.base.position, Eigen::Vector3d(0.01, -0.02, 0.2));
  EXPECT_EQ(h.base.rpy, Eigen::Vector3d(0.1, 0.2, 0.3));
  ASSERT_EQ(h.fingers.size(), 2u);
  EXPECT_EQ(h.fingers[1].name, "right");
  EXPECT_EQ(h.fingers[1].tip_link, "right_tip");
  ASSERT_EQ(h.initial_q.size(), 2u);
  EXPECT_EQ(h.initial_q[1], (std::pair<std::string, double>("right_j2", -0.25)));
  EXPECT_EQ(h.fingertip_friction, 1.2);
  EXPECT_EQ(h.fingertip_spinning_friction, 0.004);
  ASSERT_TRUE(h.fingertip_contact.has_value());
  EXPECT_EQ(h.fingertip_contact->stiffness, 3000.0);
  EXPECT_EQ(h.fingertip_contact->damping, 1.5);

  // objects, all four shapes
  ASSERT_EQ(sc.objects.size(), 4u);
  const ObjectSpec& o = sc.objects[0];
  EXPECT_EQ(o.shape.size_m, Eigen::Vector3d(0.04, 0.05, 0.06));
  EXPECT_EQ(o.mass, 0.075);
  EXPECT_EQ(o.pose.position, Eigen::Vector3d(0, 0, 0.03));
  EXPECT_EQ(o.pose.rpy, Eigen::Vector3d(0, 0, 1.5));
  EXPECT_EQ(o.friction, 0.7);
  EXPECT_EQ(o.spinning_friction, 0.001);
  EXPECT_EQ(o.rolling_friction, 0.0005);
  EXPECT_EQ(o.restitution, 0.1);
  ASSERT_TRUE(o.contact.has_value());
  EXPECT_EQ(o.contact->stiffness, 2500.0);
  EXPECT_EQ(o.contact->damping, 2.0);
  EXPECT_EQ(o.texture.wavelength, 0.001);
  EXPECT_EQ(o.texture.amplitude, 4.0);
  EXPECT_EQ(sc.objects[1].shape.type, Shape::Type::kSphere);
  EXPECT_EQ(sc.objects[1].shape.size_m, Eigen::Vector3d(0.02, 0, 0));
  EXPECT_EQ(sc.objects[1].mass, 0.1);  // default
  EXPECT_EQ(sc.objects[2].shape.type, Shape::Type::kCylinder);
  EXPECT_EQ(sc.objects[2].shape.size_m, Eigen::Vector3d(0.03, 0.1, 0));
  EXPECT_EQ(sc.objects[3].shape.type, Shape::Type::kCapsule);
  EXPECT_EQ(sc.objects[3].shape.size_m, Eigen::Vector3d(0.01, 0.04, 0));

  // table
  EXPECT_TRUE(sc.table.present);
  EXPECT_EQ(sc.table.height, 0.01);
  EXPECT_EQ(sc.table.size, Eigen::Vector3d(0.8, 0.7, 0.04));
  EXPECT_EQ(sc.table.center, Eigen::Vector2d(0.1, -0.1));
  EXPECT_EQ(sc.table.friction, 0.55);
  ASSERT_TRUE(sc.table.contact.has_value());
  EXPECT_EQ(sc.table.contact->stiffness, 50000.0);
  EXPECT_EQ(sc.table.texture.wavelength, 0.002);
  EXPECT_EQ(sc.table.texture.amplitude, 3.0);

  // obstacles
  ASSERT_EQ(sc.obstacles.size(), 2u);
  const ObstacleSpec& post = sc.obstacles[0];
  EXPECT_EQ(post.name, "post");
  EXPECT_EQ(post.shape.type, Shape::Type::kCylinder);
  EXPECT_EQ(post.pose.position, Eigen::Vector3d(0.1, 0, 0.05));
  EXPECT_EQ(post.friction, 0.4);
  ASSERT_TRUE(post.contact.has_value());
  EXPECT_EQ(post.contact->damping, 5.0);
  ASSERT_EQ(post.waypoints.size(), 2u);
  EXPECT_EQ(post.waypoints[1].t, 1.5);
  EXPECT_EQ(post.waypoints[1].position, Eigen::Vector3d(0.15, 0, 0.05));
  EXPECT_TRUE(sc.obstacles[1].waypoints.empty());
  EXPECT_FALSE(sc.obstacles[1].contact.has_value());

  // sensors
  const SensorSpec& se = sc.sensors;
  EXPECT_EQ(se.encoder_resolution, 2e-5);
  EXPECT_EQ(se.encoder_noise, 1e-4);
  EXPECT_EQ(se.joint_torque_noise, 0.002);
  EXPECT_EQ(se.tip_force_bandwidth_hz, 150.0);
  EXPECT_EQ(se.tip_force_noise, 0.01);
  EXPECT_EQ(se.skin_accel_rate_hz, 5000.0);
  EXPECT_EQ(se.skin_accel_noise, 0.05);
  EXPECT_EQ(se.skin_accel_gain, 0.9);
  EXPECT_EQ(se.stress_rate_bandwidth_hz, 180.0);
  EXPECT_EQ(se.stress_rate_noise, 0.5);
  EXPECT_EQ(se.stress_rate_contact_area, 4e-5);

  // disturbances
  ASSERT_EQ(sc.disturbances.size(), 3u);
  const DisturbanceSpec& knock = sc.disturbances[0];
  EXPECT_EQ(knock.type, DisturbanceSpec::Type::kImpulse);
  EXPECT_EQ(knock.object, "object");
  EXPECT_EQ(knock.t, 2.0);
  EXPECT_EQ(knock.impulse, Eigen::Vector3d(0.01, 0, 0));
  EXPECT_EQ(knock.point, Eigen::Vector3d(0, 0, 0.01));
  const DisturbanceSpec& strip = sc.disturbances[1];
  EXPECT_EQ(strip.type, DisturbanceSpec::Type::kPull);
  EXPECT_EQ(strip.duration, 0.5);
  EXPECT_EQ(strip.force, Eigen::Vector3d(0, 0, -5));
  EXPECT_EQ(sc.disturbances[2].type, DisturbanceSpec::Type::kForceProfile);
  EXPECT_EQ(sc.disturbances[2].object, "ball");

  // physics
  EXPECT_EQ(sc.physics.rate_hz, 5000.0);
  EXPECT_EQ(sc.physics.gravity, Eigen::Vector3d(0, 0, -9.8));
  EXPECT_EQ(sc.physics.solver_iterations, 80);
  EXPECT_EQ(sc.physics.seed, 42u);

  // task
  const TaskSpec& t = sc.task;
  EXPECT_EQ(t.root, "Main");
  EXPECT_EQ(t.control_rate_hz, 500.0);
  const EventSpec* knocked = t.find_event("knocked");
  ASSERT_NE(knocked, nullptr);
  EXPECT_EQ(knocked->hysteresis, 0.05);  // default
  ASSERT_EQ(knocked->sensor.size(), 2u);
  EXPECT_EQ(knocked->sensor[0].cdf.family(), Cdf::Family::kTrapezoid);
  EXPECT_EQ(knocked->sensor[1].cdf.family(), Cdf::Family::kPiecewiseLinear);
  EXPECT_DOUBLE_EQ(knocked->sensor[1].cdf(0.75), 0.625);
  EXPECT_EQ(knocked->sensor[1].weight, 0.5);
  const EventSpec* contact = t.find_event("contact_left");
  ASSERT_NE(contact, nullptr);
  EXPECT_EQ(contact->sensor[1].cdf.family(), Cdf::Family::kSigmoid);
  EXPECT_DOUBLE_EQ(contact->sensor[1].cdf(0.2), 0.5);

  const PhaseSpec* main = t.find_phase("Main");
  ASSERT_NE(main, nullptr);
  EXPECT_EQ(main->description, "the top of the task");
  EXPECT_EQ(*main->timeout_s, 11.0);
  const PhaseSpec* approach = t.find_phase("Approach");
  ASSERT_NE(approach, nullptr);
  EXPECT_EQ(approach->startup.type, "hold");
  EXPECT_EQ(approach->startup.params["duration_s"].as<double>(), 0.1);
  ASSERT_EQ(approach->constraints.size(), 2u);
  const ConstraintSpec& lim = approach->constraints[0];
  EXPECT_EQ(lim.name, "j1_limit");
  EXPECT_EQ(lim.impl.type, "joint_position");
  EXPECT_EQ(lim.impl.params["joint"].as<std::string>(), "left_j1");
  EXPECT_EQ(*lim.soft, 1.4);
  EXPECT_EQ(*lim.hard, 1.5);
  EXPECT_TRUE(lim.upper);
  EXPECT_EQ(lim.event, "j1_over");
  EXPECT_EQ(lim.path, "task.phases.Approach.constraints.j1_limit");
  const ConstraintSpec& floor = approach->constraints[1];
  EXPECT_FALSE(floor.upper);
  EXPECT_FALSE(floor.hard.has_value());
  EXPECT_EQ(floor.event, "j1_floor");  // default: the name
  const ExitSpec* retry = find_exit(*approach, "timeout");
  ASSERT_NE(retry, nullptr);
  EXPECT_EQ(retry->to.name, "Approach");
  EXPECT_EQ(retry->exhausted.kind, TargetSpec::Kind::kPhase);
  EXPECT_EQ(retry->exhausted.name, "Relax");
  const PhaseSpec* push = t.find_phase("Push");
  ASSERT_NE(push, nullptr);
  EXPECT_EQ(push->outcome, "success");
  const ExitSpec* done = find_exit(*push, "trajectory_done");
  ASSERT_NE(done, nullptr);
  EXPECT_EQ(done->to.kind, TargetSpec::Kind::kPhase);
  EXPECT_EQ(done->to.name, "Relax");
  const ExitSpec* knocked_exit = find_exit(*push, "knocked");
  ASSERT_NE(knocked_exit, nullptr);
  EXPECT_EQ(knocked_exit->to.kind, TargetSpec::Kind::kOutcome);
  EXPECT_EQ(knocked_exit->to.name, "failure");
  const ExitSpec* started = find_exit(*push, "startup_done");
  ASSERT_NE(started, nullptr);
  EXPECT_EQ(started->retries, 0);
}

TEST(SceneLoader, PoseIsometryFollowsUrdfRpy) {
  PoseSpec p;
  p.position = {1, 2, 3};
  p.rpy = {0, 0, M_PI / 2};
  const Eigen::Isometry3d X = p.isometry();
  EXPECT_TRUE(X.translation().isApprox(Eigen::Vector3d(1, 2, 3)));
  EXPECT_TRUE((X.linear() * Eigen::Vector3d::UnitX()).isApprox(Eigen::Vector3d::UnitY()));
  // roll first, then pitch, then yaw about the fixed axes: R = Rz * Ry * Rx
  p.rpy = {M_PI / 2, M_PI / 2, 0};
  EXPECT_TRUE((p.isometry().linear() * Eigen::Vector3d::UnitY()).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
}

// --- one test per kind of error ---

TEST(SceneLoader, SyntaxErrorAtItsMark) {
  const auto s = load("hand: {urdf: a.urdf\ntask:\n  phases: []\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:2:5: error: YAML syntax error: end of map flow not found"}));
}

TEST(SceneLoader, EmptyAndNonMapDocuments) {
  EXPECT_EQ(errors(load("")), (Strings{"test.yaml: error: the scene is empty; expected a map with `hand` and `task`"}));
  EXPECT_EQ(errors(load("- 1\n- 2\n")), (Strings{"test.yaml:1:1: error: expected a map with `hand` and `task`, got a list"}));
  EXPECT_EQ(errors(load("a: 1\n---\nb: 2\n")), (Strings{"test.yaml:3:1: error: expected one YAML document, got 2"}));
}

// --- bounded parsing ---

TEST(SceneLoader, DeepNestingSaysWhatIsWrong) {
  std::string deep = "a: ";
  for (int i = 0; i < 10000; ++i) deep += "[";
  for (int i = 0; i < 10000; ++i) deep += "]";
  EXPECT_EQ(errors(load(deep + "\n")),
            (Strings{"test.yaml:1:67: error: nesting deeper than 64 levels (maps and lists inside each other); "
                     "expected at most 64"}));
  // 64 levels are fine as far as parsing goes (the scene is then wrong for other reasons)
  std::string ok = "a: ";
  for (int i = 0; i < 63; ++i) ok += "[";
  for (int i = 0; i < 63; ++i) ok += "]";
  for (const auto& e : errors(load(ok + "\n"))) EXPECT_EQ(e.find("nesting"), std::string::npos) << e;
}

TEST(SceneLoader, ElementCountIsCappedWhileParsing) {
  // the root map, then a key and a value a line: the 100001st element is line 50000's value
  std::string keys;
  for (int i = 0; i < 60000; ++i) keys += "k" + std::to_string(i) + ": 1\n";
  EXPECT_EQ(errors(load(keys)),
            (Strings{"test.yaml:50000:9: error: more than 100000 elements (keys, values and list items); expected at "
                     "most 100000"}));
}

TEST(SceneLoader, TextAfterTheDocumentIsAnError) {
  // yaml-cpp's LoadAll looped on these without end, and its Load ignores the `,`
  EXPECT_EQ(errors(load("- 1\n,\n")),
            (Strings{"test.yaml:2:1: error: YAML syntax error: unexpected `,`; a comma separates items only inside "
                     "[...] or {...}"}));
  EXPECT_EQ(errors(load("\"a\"\n, b\n")),
            (Strings{"test.yaml:2:1: error: YAML syntax error: unexpected `,`; a comma separates items only inside "
                     "[...] or {...}"}));
  EXPECT_EQ(errors(load("a: 1\n,\n")), (Strings{"test.yaml:2:1: error: YAML syntax error: end of map not found"}));
  EXPECT_EQ(errors(load("a: 1\n---\nb: 2\n---\nc: 3\n")),
            (Strings{"test.yaml:3:1: error: expected one YAML document, got 3"}));
}

TEST(SceneLoader, FileSizeIsLimited) {
  const std::string file = ::testing::TempDir() + "dexphase_scene_loader_big.yaml";
  {
    std::ofstream out(file, std::ios::binary);
    const std::string line = "# " + std::string(1021, 'x') + "\n";  // 1 KiB
    for (int i = 0; i < 17 * 1024; ++i) out << line;
  }
  const LoadedScene s = load_scene_file(file);
  std::remove(file.c_str());
  EXPECT_EQ(errors(s), (Strings{file + ": error: cannot read the scene file: it is 17825792 bytes, more than the "
                                       "limit of 16 MiB (16777216 bytes)"}));
  EXPECT_EQ(errors(load_scene_file(kExamples)),
            (Strings{kExamples + ": error: cannot read the scene file: it is a directory, not a file"}));
  EXPECT_EQ(errors(load(std::string((std::size_t{16} << 20) + 1, '#'))),
            (Strings{"test.yaml: error: the document is 16777217 bytes, more than the limit of 16 MiB (16777216 "
                     "bytes)"}));
}

// A preparsed document serves one load of the same text, with every message at the place
// a parse of the text gives, and the overrides applied to it as to a fresh parse.
TEST(SceneLoader, APreparsedDocumentServesOneLoadAsAParseWould) {
  const std::string file = ::testing::TempDir() + "dexphase_scene_loader_preparse.yaml";
  {
    std::ofstream out(file);
    out << "hand: {urdf: " << kScenes << "/hands/two_finger.urdf}\n"
        << "task:\n  control_rate_hz: 1000\n  phases:\n    Top: {type: manager, chain: [Hold]}\n"
        << "    Hold: {type: action, law: joint_impedance, timeout_s: 1.0, params: {bogus: 1}}\n"
        << "duration_s: 2\n";
  }
  LoadOptions with_set;
  with_set.overrides = {parse_override("duration_s=3")};
  const LoadedScene fresh = load_scene_file(file, with_set);
  ASSERT_FALSE(errors(fresh).empty()) << "the scene holds an error whose place the messages give";
  const std::size_t before = preparsed_scene_count();
  ASSERT_TRUE(preparse_scene_file(file));
  EXPECT_EQ(preparsed_scene_count(), before + 1);
  const LoadedScene kept = load_scene_file(file, with_set);
  EXPECT_EQ(preparsed_scene_count(), before) << "the load took the kept document";
  EXPECT_EQ(errors(kept), errors(fresh)) << "the same messages at the same lines and columns";
  EXPECT_EQ(kept.spec.duration_s, 3.0) << "the override applied to the kept document";
  // the document served that load; the next one parses the text again, whole
  const LoadedScene again = load_scene_file(file);
  EXPECT_EQ(again.spec.duration_s, 2.0) << "the kept document was taken (an override never leaks into it)";
  EXPECT_EQ(errors(again), errors(load_scene_file(file)));
  // a text that changed since it was parsed is parsed anew
  ASSERT_TRUE(preparse_scene_file(file));
  {
    std::ofstream out(file, std::ios::app);
    out << "# changed\n";
  }
  EXPECT_EQ(load_scene_file(file).spec.duration_s, 2.0);
  EXPECT_EQ(preparsed_scene_count(), before + 1) << "the old text's document stays unused";
  EXPECT_FALSE(preparse_scene_file(::testing::TempDir() + "dexphase_absent.yaml"));
  std::remove(file.c_str());
}

// A kept document had its own keys checked when it was parsed: a load of it checks only
// what the overrides set, with the messages a fresh parse gives; a document with a
// duplicate key of its own is not kept, and its load says so as any load does.
TEST(SceneLoader, APreparsedDocumentsDuplicateKeysAreFoundAsInAFreshParse) {
  const std::string file = ::testing::TempDir() + "dexphase_scene_loader_preparse_dup.yaml";
  auto write = [&](const std::string& extra) {
    std::ofstream out(file);
    out << "hand: {urdf: " << kScenes << "/hands/two_finger.urdf}" << kBase.substr(kBase.find('\n'))
        << "duration_s: 2\n" << extra;
  };
  write("");
  for (const std::vector<std::string>& sets :
       {std::vector<std::string>{"physics={rate_hz: 4000, seed: 1, seed: 2}"},
        std::vector<std::string>{"duration_s=3", "task.phases.A={name: A, fingers: [left], law: {type: relax}, "
                                                 "outcome: success, outcome: failure}"},
        std::vector<std::string>{"objects=[{name: c, shape: {type: box, size: [0.04, 0.04, 0.04]}, mass: 0.1, "
                                 "mass: 0.2, pose: {position: [0, 0, 0.02]}}]"}}) {
    LoadOptions with_sets;
    for (const std::string& set : sets) with_sets.overrides.push_back(parse_override(set));
    const LoadedScene fresh = load_scene_file(file, with_sets);
    ASSERT_FALSE(errors(fresh).empty()) << sets.back();
    EXPECT_NE(errors(fresh).front().find("duplicate key"), std::string::npos) << errors(fresh).front();
    ASSERT_TRUE(preparse_scene_file(file));
    const std::size_t kept_before = preparsed_scene_count();
    const LoadedScene kept = load_scene_file(file, with_sets);
    EXPECT_EQ(preparsed_scene_count(), kept_before - 1) << "the load took the kept document";
    EXPECT_EQ(errors(kept), errors(fresh)) << sets.back();
  }
  write("duration_s: 4\n");
  const std::size_t before = preparsed_scene_count();
  EXPECT_FALSE(preparse_scene_file(file)) << "a document with a duplicate key is not kept";
  EXPECT_EQ(preparsed_scene_count(), before);
  EXPECT_EQ(errors(load_scene_file(file)),
            (Strings{file + ":13:1: error: duration_s: duplicate key `duration_s` (first given at line 12)"}));
  std::remove(file.c_str());
}

TEST(SceneLoader, RequiredSections) {
  EXPECT_EQ(errors(load("duration_s: 1\n")),
            (Strings{"test.yaml:1:1: error: missing required key `hand` (the hand: {urdf: FILE, ...})",
                     "test.yaml:1:1: error: missing required key `task` (phases, events and features)"}));
}

TEST(SceneLoader, WrongType) {
  EXPECT_EQ(errors(load(kBase + "duration_s: abc\n")),
            (Strings{"test.yaml:12:13: error: duration_s: expected a number in (0, 86400], got \"abc\""}));
  EXPECT_EQ(errors(load(kBase + "objects: {name: x}\n")),
            (Strings{"test.yaml:12:10: error: objects: expected a list, got a map"}));
}

TEST(SceneLoader, ThresholdOutOfRange) {
  const auto s = load(kBase + "  events:\n    - name: e\n      preparatory: 1.5\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:14:20: error: task.events.e.preparatory: expected a number in [0, 1], got 1.5"}));
}

TEST(SceneLoader, CommitmentBelowPreparatory) {
  const auto s = load(kBase + "  events:\n    - name: e\n      preparatory: 0.6\n      commitment: 0.5\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:15:19: error: task.events.e.commitment: the commitment threshold 0.5 is "
                                "below the preparatory threshold 0.6"}));
}

TEST(SceneLoader, HysteresisAbovePreparatory) {
  const auto s = load(kBase + "  events:\n    - name: e\n      preparatory: 0.1\n      hysteresis: 0.2\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:15:19: error: task.events.e.hysteresis: the hysteresis must lie in [0, "
                                "preparatory] = [0, 0.1], got 0.2"}));
}

TEST(SceneLoader, NegativeMassAndSize) {
  const auto s = load(kBase +
                      "objects:\n"
                      "  - name: object\n"
                      "    shape: {type: box, size: [0.04, 0.04, -0.04]}\n"
                      "    mass: -1\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:14:30: error: objects.object.shape.size: expected 3 numbers > 0, got -0.04",
                                "test.yaml:15:11: error: objects.object.mass: expected a number > 0, got -1"}));
}

TEST(SceneLoader, NegativeDuration) {
  EXPECT_EQ(errors(load(kBase + "duration_s: -2\n")),
            (Strings{"test.yaml:12:13: error: duration_s: expected a number in (0, 86400], got -2"}));
  const std::string timeout = kBase + "      timeout_s: -1\n";
  EXPECT_EQ(errors(load(timeout)),
            (Strings{"test.yaml:12:18: error: task.phases.A.timeout_s: expected a number in (0, 86400], got -1"}));
}

TEST(SceneLoader, RateNotPositive) {
  EXPECT_EQ(errors(load(kBase + "physics: {rate_hz: 0}\n")),
            (Strings{"test.yaml:12:20: error: physics.rate_hz: expected a number in (0, 1e+06], got 0"}));
  EXPECT_EQ(errors(load(kBase + "  control_rate_hz: -5\n")),
            (Strings{"test.yaml:12:20: error: task.control_rate_hz: expected a number in [1, 100000], got -5"}));
}

TEST(SceneLoader, CommandDelayIsAWholeNumberOfPeriodsUpTo16) {
  const auto s = load(kBase + "physics: {command_delay_periods: 2}\n");
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.spec.physics.command_delay_periods, 2);
  EXPECT_EQ(load(kBase).spec.physics.command_delay_periods, 0);
  const auto too_many = load(kBase + "physics: {command_delay_periods: 17}\n");
  EXPECT_EQ(errors(too_many),
            (Strings{"test.yaml:12:34: error: physics.command_delay_periods: expected a number in [0, 16], got 17"}));
  EXPECT_FALSE(load(kBase + "physics: {command_delay_periods: 0.5}\n").ok());
  EXPECT_FALSE(load(kBase + "physics: {command_delay_periods: -1}\n").ok());
}

TEST(SceneLoader, PhysicsRateNotAMultipleOfControlRate) {
  EXPECT_EQ(errors(load(kBase + "physics: {rate_hz: 2500}\n")),
            (Strings{"test.yaml:12:20: error: physics.rate_hz: the physics rate 2500 Hz is not a whole multiple of "
                     "the control rate 1000 Hz"}));
  EXPECT_EQ(errors(load(kBase + "sensors: {skin_accel: {rate_hz: 500}}\n")),
            (Strings{"test.yaml:12:33: error: sensors.skin_accel.rate_hz: the skin accelerometer rate 500 Hz is not "
                     "a whole multiple of the control rate 1000 Hz"}));
  // with the default physics rate, the message points at the control rate
  EXPECT_EQ(errors(load(kBase + "  control_rate_hz: 3000\n")),
            (Strings{"test.yaml:12:20: error: physics.rate_hz: the physics rate 4000 Hz is not a whole multiple of "
                     "the control rate 3000 Hz",
                     "test.yaml:12:20: error: sensors.skin_accel.rate_hz: the skin accelerometer rate 4000 Hz is not "
                     "a whole multiple of the control rate 3000 Hz"}));
  EXPECT_TRUE(load(kBase + "physics: {rate_hz: 3000}\n  \n").ok());
}

TEST(SceneLoader, DuplicateNames) {
  const auto s = load(kBase +
                      "objects:\n"
                      "  - {name: cube, shape: {type: sphere, radius: 0.01}}\n"
                      "  - {name: cube, shape: {type: sphere, radius: 0.02}}\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:14:5: error: objects.cube: duplicate object name `cube` (first declared at "
                                "line 13)"}));
  ASSERT_EQ(s.spec.objects.size(), 1u);
  EXPECT_EQ(s.spec.objects[0].shape.size_m.x(), 0.01);
}

TEST(SceneLoader, DuplicateKey) {
  const auto s = load(kBase + "duration_s: 1\nduration_s: 2\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:13:1: error: duration_s: duplicate key `duration_s` (first given at line 12)"}));
  // deeper: the path names a list item by its name, else by its index
  const auto nested = load(kBase + "objects:\n  - {name: c, shape: {type: sphere, radius: 0.02}, mass: 1, mass: 2}\n"
                                   "duration_s: 1\nphysics: {gravity: [0, 0, -9.81], seed: 1, seed: 2}\n");
  EXPECT_EQ(errors(nested),
            (Strings{"test.yaml:13:61: error: objects.c.mass: duplicate key `mass` (first given at line 13)",
                     "test.yaml:15:44: error: physics.seed: duplicate key `seed` (first given at line 15)"}));
}

TEST(SceneLoader, UnknownKeySuggestsTheNearest) {
  const auto s = load(kBase + "objects:\n  - name: cube\n    shape: {type: sphere, radius: 0.01}\n    masss: 1\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:15:5: error: objects.cube.masss: unknown key `masss`; did you mean `mass`?"}));
  EXPECT_EQ(errors(load(kBase + "  phses: []\n")),
            (Strings{"test.yaml:12:3: error: task.phses: unknown key `phses`; did you mean `phases`?"}));
}

TEST(SceneLoader, ShapeErrors) {
  EXPECT_EQ(errors(load(kBase + "objects:\n  - {name: c, shape: {type: cone}}\n")),
            (Strings{"test.yaml:13:29: error: objects.c.shape.type: expected one of box, sphere, cylinder, capsule, "
                     "got \"cone\""}));
  EXPECT_EQ(errors(load(kBase + "objects:\n  - {name: c, shape: {type: cylinder, radius: 0.01}}\n")),
            (Strings{"test.yaml:13:22: error: objects.c.shape: missing required key `length` (a number in (0, 100])"}));
  EXPECT_EQ(errors(load(kBase + "objects:\n  - {name: c}\n")),
            (Strings{"test.yaml:13:5: error: objects.c: missing required key `shape` ({type: box, size: [x, y, z]} "
                     "or a sphere, cylinder or capsule)"}));
}

TEST(SceneLoader, WaypointTimesIncreaseStrictly) {
  const auto s = load(kBase +
                      "obstacles:\n"
                      "  - name: post\n"
                      "    shape: {type: sphere, radius: 0.01}\n"
                      "    waypoints: [{t: 0, position: [0, 0, 0]}, {t: 0, position: [1, 0, 0]}]\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:15:50: error: obstacles.post.waypoints.1.t: waypoint times must increase "
                                "strictly, got 0 after 0"}));
}

TEST(SceneLoader, DisturbanceNamesAnObject) {
  const auto s = load(kBase +
                      "objects: [{name: cube, shape: {type: sphere, radius: 0.01}}]\n"
                      "disturbances: [{name: d, type: impulse, object: cub, t: 1, impulse: [0, 0, 1]}]\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:13:49: error: disturbances.d.object: unknown object `cub`; did you mean "
                                "`cube`?"}));
  const auto pull = load(kBase +
                         "objects: [{name: cube, shape: {type: sphere, radius: 0.01}}]\n"
                         "disturbances: [{name: d, type: pull, object: cube, t: 1, force: [0, 0, 1]}]\n");
  EXPECT_EQ(errors(pull), (Strings{"test.yaml:13:16: error: disturbances.d: missing required key `duration` (a number "
                                   "in (0, 86400])"}));
}

TEST(SceneLoader, CdfBuilderErrorAtTheValue) {
  const auto s = load(kBase +
                      "  features: [{name: f, type: constant, value: 1}]\n"
                      "  events:\n"
                      "    - name: e\n"
                      "      sensor: [{feature: f, cdf: {type: ramp, from: 0.3, to: 0.3}}]\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:15:62: error: task.events.e.sensor.f.cdf.to: a ramp's `from` and `to` "
                                "must differ, got 0.3 for both (a jump is a `step`)"}));
}

TEST(SceneLoader, ContextTermsHaveNoWeight) {
  const auto s = load(kBase +
                      "  events:\n"
                      "    - name: e\n"
                      "      context: [{feature: time_in_phase, weight: 2, cdf: {type: step, at: 1}}]\n");
  EXPECT_EQ(errors(s), (Strings{"test.yaml:14:50: error: task.events.e.context.time_in_phase.weight: context terms "
                                "have no weight (weights belong to sensor terms)"}));
}

TEST(SceneLoader, ExitSpecForms) {
  const std::string head = kBase + "      exits:\n";
  EXPECT_EQ(errors(load(head + "        e1: {to: A, outcome: x}\n")).front(),
            "test.yaml:13:30: error: task.phases.A.exits.e1.outcome: give either `to` (a phase) or `outcome`, not "
            "both");
  EXPECT_EQ(errors(load(head + "        e1: {to: A, retries: 1}\n")).front(),
            "test.yaml:13:30: error: task.phases.A.exits.e1.retries: `retries` needs `exhausted`: where the exit "
            "leads once the retries are spent");
  EXPECT_EQ(errors(load(head + "        e1: {outcome: x, exhausted: A}\n")).front(),
            "test.yaml:13:37: error: task.phases.A.exits.e1.exhausted: `exhausted` needs `retries`");
  EXPECT_EQ(errors(load(head + "        e1: {retries: -1}\n")).front(),
            "test.yaml:13:13: error: task.phases.A.exits.e1: missing `to` (a phase) or `outcome`");
  EXPECT_EQ(errors(load(head + "        e1: [A]\n")).front(),
            "test.yaml:13:13: error: task.phases.A.exits.e1: expected a phase name or a map with `to` (a phase) or "
            "`outcome`, got a list");
}

TEST(SceneLoader, KeysOfTheOtherPhaseType) {
  const std::string manager_law = R"(hand: {urdf: ../hands/two_finger.urdf}
task:
  phases:
    - name: Top
      type: manager
      law: {type: relax}
      chains:
        - {name: main, entry: A, phases: [A]}
    - name: A
      chains: []
      outcome: success
)";
  EXPECT_EQ(errors(load(manager_law)),
            (Strings{"test.yaml:6:12: error: task.phases.Top.law: `law` belongs to action phases; a manager phase "
                     "runs chains",
                     "test.yaml:10:15: error: task.phases.A.chains: `chains` belong to manager phases (add `type: "
                     "manager`)"}));
}

TEST(SceneLoader, UrdfNotFound) {
  const std::string text = "hand: {urdf: nothere.urdf}\n" + kBase.substr(kBase.find('\n') + 1);
  EXPECT_EQ(errors(load(text, LoadOptions{})),
            (Strings{"test.yaml:1:14: error: hand.urdf: cannot read the URDF file " + kExamples +
                     "/nothere.urdf: no such file"}));
  // without loading the hand, only the path is resolved
  EXPECT_TRUE(load(text).ok());
}

TEST(SceneLoader, UrdfIsADirectory) {
  const std::string text = "hand: {urdf: ../hands}\n" + kBase.substr(kBase.find('\n') + 1);
  EXPECT_EQ(errors(load(text, LoadOptions{})),
            (Strings{"test.yaml:1:14: error: hand.urdf: cannot read the URDF file " + kScenes +
                     "/hands: it is a directory, not a file"}));
}

TEST(SceneLoader, UrdfThatIsNotXml) {
  // a scene given as the hand
  const std::string text = "hand: {urdf: two_finger_grasp.yaml}\n" + kBase.substr(kBase.find('\n') + 1);
  const Strings e = errors(load(text, LoadOptions{}));
  ASSERT_EQ(e.size(), 1u);
  EXPECT_EQ(e[0].substr(0, e[0].find(": error:")), kExamples + "/two_finger_grasp.yaml");
  EXPECT_NE(e[0].find("error: hand: not an XML file: a URDF starts with `<?xml` or `<robot`, this one with `"),
            std::string::npos)
      << e[0];
}

TEST(SceneLoader, UnknownJointAndFinger) {
  std::string text = kBase;
  text.replace(0, text.find('\n'),
               "hand: {urdf: ../hands/two_finger.urdf, initial_q: {left_j3: 0.1, right_j1: 2}}");
  text.replace(text.find("[left]"), 6, "[left, lefft]");
  const auto s = load(text, LoadOptions{});
  EXPECT_EQ(errors(s),
            (Strings{"test.yaml:1:52: error: hand.initial_q.left_j3: unknown joint `left_j3`; did you mean `left_j1`?",
                     "test.yaml:1:66: error: hand.initial_q.right_j1: initial position 2 is outside the joint's "
                     "limits [-1.6, 1.6]",
                     "test.yaml:8:7: error: task.phases.A.fingers: unknown finger `lefft`; did you mean `left`? (the "
                     "hand's fingers are left, right)"}));
}

// a mimic follower is no entry of q: its position comes from its leader's
TEST(SceneLoader, InitialQOfAMimicFollowerIsRefused) {
  std::string text = kBase;
  const std::string gripper = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf";
  text.replace(0, text.find('\n'), "hand: {urdf: " + gripper + ", initial_q: {grip: 0.01, right_tilt: 0.1}}");
  const auto s = load(text, LoadOptions{});
  const std::string col = std::to_string(std::string("hand: {urdf: " + gripper + ", initial_q: {grip: 0.01, ").size() + 1);
  EXPECT_EQ(errors(s), (Strings{"test.yaml:1:" + col +
                                ": error: hand.initial_q.right_tilt: joint `right_tilt` mimics `grip` and moves with "
                                "it; set `grip` instead"}));
  text.replace(text.find(", right_tilt: 0.1"), 17, "");
  EXPECT_TRUE(load(text, LoadOptions{}).ok()) << load(text, LoadOptions{}).diagnostics.str();
}

// hand.joint_limits replaces a joint's URDF range in the model (the simulator's limits
// come from it); the follower's range is checked against its leader's anew
TEST(SceneLoader, JointLimitsReplaceTheURDFsRange) {
  const std::string gripper = std::string(DEXPHASE_SOURCE_DIR) + "/tests/data/mimic_gripper.urdf";
  const auto with = [&](const std::string& limits) {
    std::string text = kBase;
    text.replace(0, text.find('\n'), "hand: {urdf: " + gripper + ", joint_limits: " + limits + "}");
    return load(text, LoadOptions{});
  };
  // the URDF's right_grip [-0.036, 0.006] holds the range grip gives it, [-0.035, 0.005]
  const auto plain = with("{}");
  ASSERT_TRUE(plain.ok()) << plain.diagnostics.str();
  EXPECT_TRUE(plain.diagnostics.empty()) << plain.diagnostics.str();
  const auto narrowed = with("{right_grip: [-0.02, 0.01], grip: [0, 0.03]}");
  ASSERT_TRUE(narrowed.ok()) << narrowed.diagnostics.str();
  const Joint& rg = narrowed.hand->joints()[static_cast<std::size_t>(narrowed.hand->joint_index("right_grip"))];
  const Joint& g = narrowed.hand->joints()[static_cast<std::size_t>(narrowed.hand->joint_index("grip"))];
  EXPECT_EQ(rg.lower, -0.02);
  EXPECT_EQ(rg.upper, 0.01);
  EXPECT_EQ(g.lower, 0.0);
  EXPECT_EQ(g.upper, 0.03);
  EXPECT_EQ(g.effort_limit, 40.0);  // the URDF's effort stays
  const Strings w = warnings(narrowed);
  ASSERT_EQ(w.size(), 1u) << narrowed.diagnostics.str();
  EXPECT_NE(w[0].find("hand.joint.right_grip.mimic: over its leader's range [0, 0.03] the joint would move over "
                      "[-0.03, 0], outside its own limits [-0.02, 0.01]"),
            std::string::npos)
      << w[0];
  const std::string head = "hand: {urdf: " + gripper + ", joint_limits: {";
  const auto col = [&](const std::string& limits, const std::string& at) {
    return std::to_string(head.size() - 1 + limits.find(at) + 1);
  };
  const std::string reversed = "{grip: [0.03, 0]}", one = "{grip: [0.03]}", unknown = "{rigth_grip: [-0.02, 0.01]}";
  EXPECT_EQ(errors(with(reversed)), (Strings{"test.yaml:1:" + col(reversed, "[") +
                                             ": error: hand.joint_limits.grip: lower limit 0.03 is not below upper "
                                             "limit 0"}));
  EXPECT_EQ(errors(with(one)), (Strings{"test.yaml:1:" + col(one, "[") +
                                        ": error: hand.joint_limits.grip: expected the joint's range [lower, upper] "
                                        "(two finite numbers, rad or m), got a list"}));
  EXPECT_EQ(errors(with(unknown)), (Strings{"test.yaml:1:" + col(unknown, "rigth") +
                                            ": error: hand.joint_limits.rigth_grip: hand 'mimic_gripper' has no joint "
                                            "`rigth_grip`; did you mean `right_grip`?"}));
}

TEST(SceneLoader, PluginParamsCheckedThroughTheRegistry) {
  std::string text = kBase;
  text.replace(text.find("{type: relax}"), 13, "{type: relax, gain: 2}");
  const auto s = load(text, LoadOptions{});
  ASSERT_EQ(errors(s).size(), 1u) << s.diagnostics.str();
  EXPECT_EQ(errors(s)[0].rfind("test.yaml:10:26: error: task.phases.A.law.gain: unknown key `gain`", 0), 0u)
      << errors(s)[0];
  EXPECT_TRUE(load(text).ok()) << "no registry check without the hand";
}

TEST(SceneLoader, AllErrorsOfAFileAtOnce) {
  const std::string text = kBase +
                           "duration_s: soon\n"                                    // 12: type
                           "objects:\n"                                            // 13
                           "  - {name: c, shape: {type: sphere, radius: 0.01}, mas: 1}\n"  // 14: unknown key
                           "  - {name: c, shape: {type: sphere, radius: 0.02}}\n"  // 15: duplicate
                           "physics: {rate_hz: 1500}\n"                            // 16: not a multiple
                           "table: {size: [1, 1, 0]}\n";                           // 17: size
  const auto s = load(text);
  EXPECT_EQ(errors(s), (Strings{
                           "test.yaml:12:13: error: duration_s: expected a number in (0, 86400], got \"soon\"",
                           "test.yaml:14:52: error: objects.c.mas: unknown key `mas`; did you mean `mass`?",
                           "test.yaml:15:5: error: objects.c: duplicate object name `c` (first declared at line 14)",
                           "test.yaml:17:15: error: table.size: expected 3 numbers > 0, got 0",
                           "test.yaml:16:20: error: physics.rate_hz: the physics rate 1500 Hz is not a whole multiple "
                           "of the control rate 1000 Hz",
                       }));
}

TEST(SceneLoader, NeverThrowsOnGarbage) {
  for (const std::string& text : {std::string("\xff\xfe\x00garbage", 10), std::string("{{{{[[[["), std::string(": : :"),
                                 std::string("task: {phases: [{name: Top, type: manager, chains: [{}]}]}\nhand: 1"),
                                 std::string("hand: {urdf: []}\ntask: {phases: [[], 1, {name: []}]}")}) {
    LoadedScene s;
    EXPECT_NO_THROW(s = load(text, LoadOptions{})) << text;
    EXPECT_FALSE(s.ok()) << text;
  }
}

TEST(SceneLoader, AliasesThatExpandWithoutBound) {
  // ten levels of ten aliases each: 10^10 elements if walked naively
  std::string text = "l0: &l0 [x, x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    const std::string prev = "*l" + std::to_string(i - 1);
    text += "l" + std::to_string(i) + ": &l" + std::to_string(i) + " [" + prev;
    for (int j = 1; j < 10; ++j) text += ", " + prev;
    text += "]\n";
  }
  const auto s = load(text);
  const auto e = errors(s);
  ASSERT_FALSE(e.empty());
  EXPECT_EQ(e[0], "test.yaml:1:1: error: the document has more than 100000 elements (aliases that expand without "
                  "bound?)");
}

// --- overrides ---

LoadedScene load_example(const std::vector<std::string>& sets, LoadOptions options = without_hand()) {
  for (const auto& s : sets) options.overrides.push_back(parse_override(s));
  return load_scene_file(kExamples + "/two_finger_grasp.yaml", options);
}

TEST(SceneOverride, ParseOverride) {
  const Override o = parse_override("objects.object.mass = 0.5");
  EXPECT_EQ(o.path, "objects.object.mass");
  EXPECT_EQ(o.value, "0.5");
  EXPECT_EQ(parse_override("a=b=c").value, "b=c");
  try {
    parse_override("objects.object.mass");
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_STREQ(e.what(), "expected PATH=VALUE (e.g. objects.object.mass=0.1), got \"objects.object.mass\"");
  }
  EXPECT_THROW(parse_override("=1"), std::invalid_argument);
  EXPECT_THROW(parse_override("a="), std::invalid_argument);
}

TEST(SceneOverride, QuotedSegmentsHoldDots) {
  // a joint named with a dot (SimLab's Allegro: joint_1.0) is one quoted segment
  const Override o = parse_override(R"(hand.initial_q."joint_1.0"=1.5)");
  EXPECT_EQ(o.path, R"(hand.initial_q."joint_1.0")");
  EXPECT_EQ(o.value, "1.5");
  // an `=` inside the quotes is part of the path
  EXPECT_EQ(parse_override(R"(hand.initial_q."a=b"=2)").value, "2");
  const auto s = load_example({R"(hand.initial_q."joint_1.0"=1.5)", R"(hand.initial_q."q\"x"=0.25)"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();  // loaded without the hand: names are not checked
  bool dotted = false, escaped = false;
  for (const auto& [joint, q] : s.spec.hand.initial_q) {
    if (joint == "joint_1.0" && q == 1.5) dotted = true;
    if (joint == "q\"x" && q == 0.25) escaped = true;
  }
  EXPECT_TRUE(dotted);
  EXPECT_TRUE(escaped);
  // without quotes the dot splits the path: `joint_1` is not a joint position map
  const auto plain = load_example({"hand.initial_q.joint_1.0=1.5"});
  EXPECT_FALSE(plain.ok());
  for (const auto& [joint, q] : plain.spec.hand.initial_q) EXPECT_NE(joint, "joint_1.0");
}

TEST(SceneOverride, MalformedQuotes) {
  const auto open = load_example({R"(hand.initial_q."joint_1.0=1.5)"});
  ASSERT_FALSE(open.ok());
  EXPECT_NE(open.diagnostics.str().find("malformed path: a quoted segment has no closing `\"`"), std::string::npos)
      << open.diagnostics.str();
  const auto after = load_example({R"(hand.initial_q."joint_1"0=1.5)"});
  ASSERT_FALSE(after.ok());
  EXPECT_NE(after.diagnostics.str().find(
                "malformed path: a quoted segment must be followed by `.` or end the path (at character 25)"),
            std::string::npos)
      << after.diagnostics.str();
}

TEST(SceneOverride, Scalars) {
  const auto s = load_example({"objects.object.mass=0.5", "duration_s=3", "physics.seed=7"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.spec.objects[0].mass, 0.5);
  EXPECT_EQ(s.spec.duration_s, 3.0);
  EXPECT_EQ(s.spec.physics.seed, 7u);
}

TEST(SceneOverride, ListItemsByName) {
  const auto s = load_example({"task.phases.CloseL.timeout_s=4", "task.phases.Grasp.chains.left.entry=ReopenL",
                               "task.phases.CloseL.exits.timeout.retries=5"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  const PhaseSpec* close = s.spec.task.find_phase("CloseL");
  EXPECT_EQ(*close->timeout_s, 4.0);
  EXPECT_EQ(close->exits[1].retries, 5);
  EXPECT_EQ(s.spec.task.find_phase("Grasp")->chains[0].entry, "ReopenL");
}

TEST(SceneOverride, EventTermsByFeature) {
  const auto s = load_example({"task.events.contact_left.sensor.force_left.weight=2",
                               "task.events.contact_right.context.time_in_phase.cdf={type: step, at: 0.5}"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.spec.task.events[0].sensor[0].weight, 2.0);
  EXPECT_EQ(s.spec.task.events[1].context[0].cdf(0.4), 0.0);
  EXPECT_EQ(s.spec.task.events[1].context[0].cdf(0.5), 1.0);
}

TEST(SceneOverride, ListItemsByIndexAndMaps) {
  auto o = without_hand();
  o.overrides = {parse_override("obstacles.post.waypoints.1.t=2.5"), parse_override("hand.base={position: [0, 0, 1]}"),
                 parse_override("objects.1.mass=0.3")};
  const auto s = load_scene_file(kExamples + "/full_scene.yaml", o);
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.spec.obstacles[0].waypoints[1].t, 2.5);
  EXPECT_EQ(s.spec.hand.base.position, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(s.spec.hand.base.rpy, Eigen::Vector3d::Zero());
  EXPECT_EQ(s.spec.objects[1].mass, 0.3);
}

TEST(SceneOverride, AddsAKeyToAMap) {
  const auto s = load_example({"objects.object.restitution=0.5", "task.phases.ReopenL.timeout_s=1"});
  ASSERT_TRUE(s.ok()) << s.diagnostics.str();
  EXPECT_EQ(s.spec.objects[0].restitution, 0.5);
  EXPECT_EQ(*s.spec.task.find_phase("ReopenL")->timeout_s, 1.0);
}

TEST(SceneOverride, LaterOverridesWin) {
  const auto s = load_example({"objects.object.mass=0.5", "objects.object.mass=0.25"});
  EXPECT_EQ(s.spec.objects[0].mass, 0.25);
}

TEST(SceneOverride, AddedUnknownKeyListsNearestPaths) {
  // in a section the declaration leaves to its reader, the reader finds the key unknown
  const auto s = load_example({"duration_s=3", "task.phases.Grasp.timeot_s=1"});
  EXPECT_EQ(errors(s), (Strings{"<command line>:--set 2: error: task.phases.Grasp.timeot_s: unknown key `timeot_s` "
                                "(added by --set); nearest valid paths: task.phases.Grasp.name, task.phases.Grasp.type, "
                                "task.phases.Grasp.exits"}));
  // a key the declaration does not know is refused at once
  EXPECT_EQ(errors(load_example({"duration_s=3", "objects.object.mas=1"})),
            (Strings{"<command line>:--set 2: error: objects.object.mas: unknown path: `objects.object.mas` is not an "
                     "element of the scene format; did you mean `objects.object.mass`?"}));
}

TEST(SceneOverride, UnknownPathListsNearestPaths) {
  const auto s = load_example({"objects.objet.mass=1", "task.phases.Nope.timeout_s=1", "physics.rate_hz.x=1"});
  EXPECT_EQ(errors(s),
            (Strings{"<command line>:--set 1: error: objects.objet.mass: unknown path: `objects.objet` does not exist "
                     "(list items are addressed by name or index); nearest valid paths: objects.object.mass, "
                     "objects.object.name, objects.object.pose",
                     "<command line>:--set 2: error: task.phases.Nope.timeout_s: unknown path: `task.phases.Nope` does "
                     "not exist (list items are addressed by name or index); nearest valid paths: "
                     "task.phases.CloseL.timeout_s, task.phases.CloseR.timeout_s, task.phases.Top.name",
                     "<command line>:--set 3: error: physics.rate_hz.x: unknown path: `physics.rate_hz` is a value, "
                     "not a map or a list; nearest valid paths: physics.rate_hz, physics.seed, physics"}));
}

TEST(SceneOverride, ValuesAreParsedWithinTheLimits) {
  // YAML::Load took the list and dropped the `,` after it
  EXPECT_EQ(errors(load_example({"objects.object.mass=- 1\n,"})),
            (Strings{"<command line>:--set 1: error: objects.object.mass: cannot parse the value \"- 1\n,\" as YAML: "
                     "unexpected `,`; a comma separates items only inside [...] or {...}"}));
  EXPECT_EQ(errors(load_example({"objects.object.mass=" + std::string(100, '[') + std::string(100, ']')})),
            (Strings{"<command line>:--set 1: error: objects.object.mass: cannot parse the value \"" +
                     std::string(100, '[') + std::string(100, ']') +
                     "\" as YAML: nesting deeper than 64 levels (maps and lists inside each other); expected at most "
                     "64"}));
}

TEST(SceneOverride, InvalidValuesAreReportedAtTheOverride) {
  const auto s = load_example({"task.events.contact_left.preparatory=1.5", "task.phases.Grasp.exits.success=Nowhere",
                               "objects.object.mass=[1,"});
  EXPECT_EQ(errors(s),
            (Strings{"<command line>:--set 3: error: objects.object.mass: cannot parse the value \"[1,\" as YAML: end "
                     "of sequence flow not found",
                     "<command line>:--set 1: error: task.events.contact_left.preparatory: expected a number in [0, 1], "
                     "got 1.5",
                     "<command line>:--set 2: error: task.phases.Grasp.exits.success: unknown phase `Nowhere`",
                     // the check that follows from the override is about Hold, which is in the file
                     kExamples + "/two_finger_grasp.yaml:97:7: error: task.phases.Hold: phase `Hold` cannot be "
                                 "reached from `Grasp`, the entry of chain `main` of `Top`"}));
}


// --- declared fingers and the defaults a scene assumes for a hand ---

// a hand whose one finger's first joint cannot sit at 0 ([0.2, 1] rad), in a temporary file
std::string offset_hand_file() {
  const std::string path = (std::filesystem::temp_directory_path() / "dexphase_offset_hand.urdf").string();
  std::ofstream out(path);
  out << R"(<robot name="offset">
  <link name="palm"/>
  <link name="a"><inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
    <collision><origin xyz="0 0 -0.02"/><geometry><sphere radius="0.008"/></geometry></collision></link>
  <link name="b"><inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
    <collision><origin xyz="0 0 -0.02"/><geometry><sphere radius="0.008"/></geometry></collision></link>
  <joint name="j1" type="revolute"><parent link="palm"/><child link="a"/><axis xyz="0 1 0"/>
    <limit lower="0.2" upper="1" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="a"/><child link="b"/><origin xyz="0 0 -0.04"/><axis xyz="0 1 0"/>
    <limit lower="-1.5" upper="-0.5" effort="1" velocity="1"/></joint>
</robot>
)";
  return path;
}

std::string offset_scene(const std::string& hand_extra) {
  return "hand:\n  urdf: " + offset_hand_file() + "\n" + hand_extra + R"(task:
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A]}
    - {name: A, fingers: [f], law: {type: relax}, outcome: success}
)";
}

TEST(SceneLoaderHandDefaults, JointsThatCannotStartAtZeroStartAtTheNearestLimit) {
  const auto s = load(offset_scene("  fingers: [{name: f, tip_link: b}]\n"), LoadOptions{});
  EXPECT_EQ(errors(s), Strings{});
  EXPECT_EQ(warnings(s), (Strings{"test.yaml:2:3: warning: hand.initial_q: 2 joints not in hand.initial_q cannot "
                                  "start at 0, which is outside its limits; started at the nearest limit: j1 [0.2, "
                                  "1] starts at 0.2, j2 [-1.5, -0.5] starts at -0.5"}));
  // the simulator and the controller start from the scene's initial_q
  EXPECT_EQ(s.spec.hand.initial_q, (std::vector<std::pair<std::string, double>>{{"j1", 0.2}, {"j2", -0.5}}));
  // a joint the scene places is left as placed
  const auto placed = load(offset_scene("  fingers: [{name: f, tip_link: b}]\n  initial_q: {j2: -1}\n"), LoadOptions{});
  EXPECT_EQ(placed.spec.hand.initial_q, (std::vector<std::pair<std::string, double>>{{"j2", -1.0}, {"j1", 0.2}}));
}

TEST(SceneLoaderHandDefaults, AnExplicitPositionOutsideTheLimitsIsStillAnError) {
  const auto s = load(offset_scene("  fingers: [{name: f, tip_link: b}]\n  initial_q: {j1: 0}\n"), LoadOptions{});
  EXPECT_EQ(errors(s), (Strings{"test.yaml:4:15: error: hand.initial_q.j1: initial position 0 is outside the "
                                "joint's limits [0.2, 1]"}));
}

TEST(SceneLoaderHandDefaults, DeclaredPadsPalmAndDensityReachTheHand) {
  const auto s = load(offset_scene("  palm_link: palm\n  default_density: 800\n"
                                   "  fingers: [{name: f, tip_link: b, tip_point: [0, 0.001, -0.028], pad_normal: [0, "
                                   "0, -3], links: [a, b]}]\n"),
                      LoadOptions{});
  ASSERT_EQ(errors(s), Strings{});
  EXPECT_EQ(s.spec.hand.palm_link, "palm");
  EXPECT_EQ(s.spec.hand.default_density, 800.0);
  ASSERT_TRUE(s.hand);
  ASSERT_EQ(s.hand->fingers().size(), 1u);
  const Finger& f = s.hand->fingers()[0];
  EXPECT_EQ(f.p_tip_L, Eigen::Vector3d(0, 0.001, -0.028));
  EXPECT_EQ(f.pad_normal_L, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(f.links, (std::vector<int>{1, 2}));
}

TEST(SceneLoaderHandDefaults, BadFingerDeclarationsAreErrorsWhereWritten) {
  const auto s = load(offset_scene("  fingers:\n    - {name: f, tip_link: b, pad_normal: [0, 0, 0], tip_pont: [0, 0, "
                                   "0]}\n    - {name: g, tip_link: c}\n"),
                      LoadOptions{});
  EXPECT_EQ(errors(s),
            (Strings{"test.yaml:4:42: error: hand.fingers.f.pad_normal: expected the pad's outward normal [x, y, z] in "
                     "the tip link frame, not zero",
                     "test.yaml:4:53: error: hand.fingers.f.tip_pont: unknown key `tip_pont`; did you mean `tip_point`?",
                     "test.yaml:5:7: error: hand.fingers.g.tip_link: tip link 'c' is not a link of hand 'offset'"}));
}

TEST(SceneLoaderHandDefaults, AllegroLoadsWithTheWarningsOfWhatWasAssumed) {
  const std::string urdf = std::string(DEXPHASE_SHARED_DIR) + "/hands/allegro_simlab/allegro_hand_description_right.urdf";
  if (!std::filesystem::exists(urdf)) GTEST_SKIP() << "the public hand models are not at " << urdf;
  const std::string text = "hand:\n  urdf: " + urdf + R"(
  fingers:
    - {name: index, tip_link: link_3.0_tip}
    - {name: middle, tip_link: link_7.0_tip}
    - {name: ring, tip_link: link_11.0_tip}
    - {name: thumb, tip_link: link_15.0_tip}
task:
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A]}
    - {name: A, fingers: [thumb], law: {type: relax}, outcome: success}
)";
  const auto s = load(text, LoadOptions{});
  EXPECT_EQ(errors(s), Strings{});
  const Strings w = warnings(s);
  ASSERT_EQ(w.size(), 3u) << s.diagnostics.str();
  EXPECT_NE(w[0].find("warning: hand.link.link_0.0.inertial: 20 moving links have no <inertial>"), std::string::npos);
  EXPECT_NE(w[1].find("warning: hand.joint.joint_0.0.limit: 16 joints have an effort limit of 0"), std::string::npos);
  EXPECT_EQ(w[2], "test.yaml:2:3: warning: hand.initial_q: 1 joint not in hand.initial_q cannot start at 0, which is "
                  "outside its limits; started at the nearest limit: joint_12.0 [0.263, 1.396] starts at 0.263");
  ASSERT_TRUE(s.hand);
  EXPECT_EQ(s.hand->fingers().size(), 4u);
  EXPECT_EQ(s.hand->dof(), 16);
}
}  // namespace
}  // namespace dexphase::control

namespace dexphase::control {
namespace {

// --- phase-relative timing (`at`) ---

// A task with two phases (A exits on timeout into B), an object, and room for the
// disturbances and obstacles of each case (from line 17 on).
const std::string kTimed = R"(hand: {urdf: ../hands/two_finger.urdf}
task:
  phases:
    - name: Top
      type: manager
      chains:
        - {name: main, entry: A, phases: [A, Hold]}
    - name: A
      fingers: [left]
      law: {type: relax}
      timeout_s: 1
      exits: {timeout: Hold}
    - name: Hold
      fingers: [left]
      law: {type: relax}
      outcome: success
objects: [{name: object, shape: {type: sphere, radius: 0.01}}]
)";

TEST(SceneLoader, PhaseRelativeTimingLoads) {
  const auto s = load(kTimed +
                      "disturbances:\n"
                      "  - {name: knock, type: impulse, impulse: [0, 0, 1], at: {phase: Hold, after_s: 0.3}}\n"
                      "  - {name: tug, type: pull, force: [0, 0, 1], duration: 0.2, at: {event: timeout}}\n"
                      "  - {name: early, type: impulse, impulse: [0, 0, 1], t: 0.5}\n"
                      "obstacles:\n"
                      "  - name: post\n"
                      "    shape: {type: sphere, radius: 0.01}\n"
                      "    at: {phase: Hold}\n"
                      "    waypoints: [{t: 0, position: [0, 0, 0]}, {t: 1, position: [1, 0, 0]}]\n");
  ASSERT_TRUE(s.ok()) << (errors(s).empty() ? "" : errors(s)[0]);
  const auto& d = s.spec.disturbances;
  ASSERT_EQ(d.size(), 3u);
  EXPECT_EQ(d[0].at.anchor, TriggerSpec::Anchor::kPhase);
  EXPECT_EQ(d[0].at.name, "Hold");
  EXPECT_DOUBLE_EQ(d[0].at.after_s, 0.3);
  EXPECT_EQ(d[1].at.anchor, TriggerSpec::Anchor::kEvent);
  EXPECT_EQ(d[1].at.name, "timeout");
  EXPECT_DOUBLE_EQ(d[1].at.after_s, 0.0);
  EXPECT_FALSE(d[2].at.present());
  EXPECT_DOUBLE_EQ(d[2].t, 0.5);
  EXPECT_EQ(s.spec.obstacles[0].at.name, "Hold");
  // the anchors in bit order: distinct, the disturbances' first, then the obstacles'
  const std::vector<WorldAnchor> anchors = world_anchors(s.spec);
  ASSERT_EQ(anchors.size(), 2u);
  EXPECT_EQ(to_string(anchors[0]), "phase Hold");
  EXPECT_EQ(to_string(anchors[1]), "event timeout");
}

TEST(SceneLoader, PhaseRelativeTimingErrorsNameTheElement) {
  auto one = [](const std::string& item) {
    return errors(load(kTimed + "disturbances:\n  - {name: d, type: impulse, impulse: [0, 0, 1], " + item + "}\n"));
  };
  EXPECT_EQ(one("at: {phase: Hodl}"),
            (Strings{"test.yaml:19:54: error: disturbances.d.at.phase: unknown phase `Hodl`; did you mean `Hold`?"}));
  EXPECT_EQ(one("at: {event: timeut}"),
            (Strings{"test.yaml:19:54: error: disturbances.d.at.event: unknown event `timeut`: no phase of the task "
                     "exits on it; did you mean `timeout`?"}));
  EXPECT_EQ(one("at: {phase: Hold, after_s: -0.1}"),
            (Strings{"test.yaml:19:77: error: disturbances.d.at.after_s: expected a number in [0, 86400], got -0.1"}));
  EXPECT_EQ(one("at: {phase: Hold, after_s: .inf}"),
            (Strings{"test.yaml:19:77: error: disturbances.d.at.after_s: expected a number in [0, 86400], got \".inf\" "
                     "(every number must be finite)"}));
  EXPECT_EQ(one("at: {phase: Hold, after_s: .nan}"),
            (Strings{"test.yaml:19:77: error: disturbances.d.at.after_s: expected a number in [0, 86400], got \".nan\" "
                     "(every number must be finite)"}));
  EXPECT_EQ(one("t: 1, at: {phase: Hold}"),
            (Strings{"test.yaml:19:60: error: disturbances.d.at: give either `t` (s since the run started) or `at` "
                     "(phase-relative: {phase: NAME, after_s: S} or {event: NAME, after_s: S}), not both"}));
  EXPECT_EQ(one("point: [0, 0, 0]"),
            (Strings{"test.yaml:19:5: error: disturbances.d: missing required key `t` (the start time, s) or `at` "
                     "({phase: NAME, after_s: S} or {event: NAME, after_s: S})"}));
  EXPECT_EQ(one("at: {phase: Hold, event: timeout}"),
            (Strings{"test.yaml:19:75: error: disturbances.d.at.event: give `phase` or `event`, not both: expected "
                     "{phase: NAME, after_s: S} or {event: NAME, after_s: S} (after_s in s, >= 0, default 0)"}));
  EXPECT_EQ(one("at: Hold"),
            (Strings{"test.yaml:19:54: error: disturbances.d.at: expected {phase: NAME, after_s: S} or {event: NAME, "
                     "after_s: S} (after_s in s, >= 0, default 0)"}));
  EXPECT_EQ(one("at: {phase: Hold, afterr_s: 1}"),
            (Strings{"test.yaml:19:68: error: disturbances.d.at.afterr_s: unknown key `afterr_s`; did you mean `after_s`?"}));
  // an obstacle: `at` without waypoints sets nothing
  const auto o = load(kTimed +
                      "obstacles:\n"
                      "  - {name: post, shape: {type: sphere, radius: 0.01}, at: {phase: Hold}}\n");
  EXPECT_EQ(errors(o), (Strings{"test.yaml:19:59: error: obstacles.post.at: `at` sets when the obstacle's waypoints "
                                "begin, but obstacle `post` has no waypoints"}));
}

}  // namespace
}  // namespace dexphase::control
