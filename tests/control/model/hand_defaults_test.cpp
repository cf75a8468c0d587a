// HandModel: the fingers a scene declares (tip point, pad normal, links, the palm) and the
// defaults it assumes where a URDF is silent (masses from collision geometry, no torque
// limit), each with the warning that says so; and SimLab's Allegro hand, which needs them.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "dexphase/control/model/hand_model.hpp"
#include "dexphase/control/spec/diagnostics.hpp"
#include "support/shared_hands.hpp"

namespace dexphase::control {
namespace {

constexpr double kPi = 3.14159265358979323846;

// a palm fixed to a root `world`, a plate fixed to the palm, one finger of two moving
// links (no <inertial> anywhere) and a fixed pad link without geometry at its end, and a
// second finger `other` with its own inertial
const char* kPlateHand = R"(<robot name="plate_hand">
  <link name="world"/>
  <link name="palm"><collision><geometry><box size="0.1 0.1 0.02"/></geometry></collision></link>
  <link name="plate"><collision><geometry><box size="0.1 0.1 0.005"/></geometry></collision></link>
  <link name="prox"><collision><origin xyz="0 0 -0.025"/><geometry><box size="0.02 0.02 0.05"/></geometry></collision></link>
  <link name="dist">
    <collision><origin xyz="0 0 -0.02"/><geometry><cylinder radius="0.01" length="0.04"/></geometry></collision>
    <collision><origin xyz="0 0 -0.04"/><geometry><sphere radius="0.01"/></geometry></collision>
  </link>
  <link name="pad"/>
  <link name="other">
    <inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial>
    <collision><origin xyz="0 0 -0.02"/><geometry><sphere radius="0.008"/></geometry></collision>
  </link>
  <joint name="mount" type="fixed"><parent link="world"/><child link="palm"/></joint>
  <joint name="bolt" type="fixed"><parent link="palm"/><child link="plate"/><origin xyz="0 0 -0.0125"/></joint>
  <joint name="j1" type="revolute"><parent link="plate"/><child link="prox"/><origin xyz="0.03 0 -0.0025"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="0" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="prox"/><child link="dist"/><origin xyz="0 0 -0.05"/>
    <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="2" velocity="1"/></joint>
  <joint name="tip" type="fixed"><parent link="dist"/><child link="pad"/><origin xyz="0 0 -0.05"/></joint>
  <joint name="k" type="revolute"><parent link="palm"/><child link="other"/><origin xyz="-0.03 0 -0.01"/>
    <axis xyz="0 -1 0"/><limit lower="-1" upper="1" effort="2" velocity="1"/></joint>
</robot>)";

struct Loaded {
  HandModel hand;
  Diagnostics warnings;
};

Loaded load(const std::vector<FingerHint>& fingers = {}, const std::string& palm = "", double density = 1000.0) {
  Diagnostics w;
  HandLoadOptions o;
  o.fingers = fingers;
  o.palm_link = palm;
  o.default_density_kg_m3 = density;
  o.warnings = &w;
  HandModel h = HandModel::from_urdf_string(kPlateHand, "plate.urdf", o);
  return {std::move(h), std::move(w)};
}

std::string load_error(const std::vector<FingerHint>& fingers, const std::string& palm = "") {
  try {
    load(fingers, palm);
  } catch (const LoadError& e) {
    return e.what();
  }
  return "";
}

std::vector<std::string> warnings_of(const Diagnostics& d) {
  std::vector<std::string> out;
  for (const auto& x : d.items()) out.push_back(x.str());
  return out;
}

FingerHint hint(const std::string& name, const std::string& tip) {
  FingerHint h;
  h.name = name;
  h.tip_link = tip;
  return h;
}

// --- defaults and their warnings ---

TEST(HandDefaults, MasslessLinksTakeTheirMassFromCollisionGeometryWithOneWarning) {
  const Loaded l = load();
  EXPECT_EQ(warnings_of(l.warnings),
            (std::vector<std::string>{
                "plate.urdf:5:3: warning: hand.link.prox.inertial: 3 moving links have no <inertial> (or a mass of "
                "0); assumed a density of 1000 kg/m^3 (hand.default_density) over the collision geometry of prox "
                "(20 g), dist (16.8 g); without collision geometry, assumed 1 g in a sphere of 5 mm radius at the "
                "link origin: pad; give each an <inertial> for its real mass",
                "plate.urdf:18:24: warning: hand.joint.j1.limit: 1 joint has an effort limit of 0 (effort=\"0\" or no "
                "<limit>), read as no torque limit: j1"}));
  const HandModel& h = l.hand;
  // a box of 0.02 x 0.02 x 0.05 m at 1000 kg/m^3, centred 25 mm down
  const Inertial& prox = h.links()[static_cast<std::size_t>(h.link_index("prox"))].inertial;
  EXPECT_NEAR(prox.mass_kg, 0.02, 1e-15);
  EXPECT_NEAR((prox.X_LC.translation() - Eigen::Vector3d(0, 0, -0.025)).norm(), 0.0, 1e-15);
  EXPECT_NEAR(prox.inertia_C(0, 0), 0.02 / 12 * (0.02 * 0.02 + 0.05 * 0.05), 1e-15);
  EXPECT_NEAR(prox.inertia_C(2, 2), 0.02 / 12 * (2 * 0.02 * 0.02), 1e-15);
  // a cylinder and a sphere: one body, parallel axes about the common centre
  const Inertial& dist = h.links()[static_cast<std::size_t>(h.link_index("dist"))].inertial;
  const double r = 0.01, len = 0.04, mc = 1000 * kPi * r * r * len, ms = 1000 * 4.0 / 3.0 * kPi * r * r * r;
  const double zc = (mc * -0.02 + ms * -0.04) / (mc + ms);
  EXPECT_NEAR(dist.mass_kg, mc + ms, 1e-15);
  EXPECT_NEAR(dist.X_LC.translation().z(), zc, 1e-15);
  const double ixx = mc * (3 * r * r + len * len) / 12 + mc * std::pow(-0.02 - zc, 2) + 0.4 * ms * r * r +
                     ms * std::pow(-0.04 - zc, 2);
  EXPECT_NEAR(dist.inertia_C(0, 0), ixx, 1e-15);
  EXPECT_NEAR(dist.inertia_C(2, 2), 0.5 * mc * r * r + 0.4 * ms * r * r, 1e-15);
  EXPECT_NEAR(dist.inertia_C(0, 1), 0.0, 1e-18);
  // no geometry: 1 g, a 5 mm sphere at the link origin
  const Inertial& pad = h.links()[static_cast<std::size_t>(h.link_index("pad"))].inertial;
  EXPECT_EQ(pad.mass_kg, 1e-3);
  EXPECT_NEAR(pad.inertia_C(1, 1), 0.4 * 1e-3 * 25e-6, 1e-18);
  // the links that do not move keep no mass
  EXPECT_EQ(h.links()[static_cast<std::size_t>(h.link_index("plate"))].inertial.mass_kg, 0.0);
  // the effort limit stays 0: no limit
  EXPECT_EQ(h.dof_joint(h.dof_index("j1")).effort_limit, 0.0);
}

TEST(HandDefaults, TheDensityScalesTheAssumedMasses) {
  const Loaded l = load({}, "", 500.0);
  EXPECT_NEAR(l.hand.links()[static_cast<std::size_t>(l.hand.link_index("prox"))].inertial.mass_kg, 0.01, 1e-15);
  EXPECT_NE(warnings_of(l.warnings)[0].find("assumed a density of 500 kg/m^3"), std::string::npos);
}

TEST(HandDefaults, RigidBodiesAreHeadedByTheLinkNearestTheRoot) {
  const HandModel& h = load().hand;
  auto body = [&](const char* name) { return h.links()[static_cast<std::size_t>(h.link_index(name))].body; };
  EXPECT_EQ(body("world"), 0);
  EXPECT_EQ(body("palm"), 0);
  EXPECT_EQ(body("plate"), 0);
  EXPECT_EQ(body("prox"), h.link_index("prox"));
  EXPECT_EQ(body("pad"), h.link_index("dist"));
}

// a marker sphere of radius 0 on a link fixed to a moving one, or on the moving link
std::string marker_hand(const std::string& marker_joint_type) {
  return R"(<robot name="marker">
  <link name="palm"/>
  <link name="tip"><inertial><mass value="0.01"/><inertia ixx="1e-7" ixy="0" ixz="0" iyy="1e-7" iyz="0" izz="1e-7"/></inertial></link>
  <link name="mark"><inertial><mass value="0.001"/><inertia ixx="1e-9" ixy="0" ixz="0" iyy="1e-9" iyz="0" izz="1e-9"/></inertial>
    <collision><geometry><sphere radius="0"/></geometry></collision></link>
  <joint name="j" type="revolute"><parent link="palm"/><child link="tip"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
  <joint name="m" type=")" + marker_joint_type + R"("><parent link="tip"/><child link="mark"/><axis xyz="0 1 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
</robot>)";
}

TEST(HandDefaults, AZeroSizeShapeOnAFixedLinkIsIgnoredWithAWarning) {
  Diagnostics w;
  HandLoadOptions o;
  o.warnings = &w;
  const HandModel h = HandModel::from_urdf_string(marker_hand("fixed"), "marker.urdf", o);
  EXPECT_EQ(warnings_of(w), (std::vector<std::string>{"marker.urdf:5:26: warning: hand.link.mark.collision: collision "
                                                      "sphere radius 0 m on a link fixed to its parent (a marker?) is "
                                                      "ignored"}));
  EXPECT_TRUE(h.links()[static_cast<std::size_t>(h.link_index("mark"))].collisions.empty());
  // on a link with its own moving joint it stays an error
  try {
    HandModel::from_urdf_string(marker_hand("revolute"), "marker.urdf", o);
    FAIL() << "expected a LoadError";
  } catch (const LoadError& e) {
    EXPECT_EQ(std::string(e.what()), "marker.urdf:5:26: error: hand.link.mark.collision: collision sphere radius 0 m "
                                     "is out of range; expected a size in (0, 10] m");
  }
}

// --- fingers ---

TEST(HandFingers, DetectedFingersSkipThePalmAndItsFixedPlate) {
  const HandModel& h = load().hand;
  ASSERT_EQ(h.fingers().size(), 2u);
  const Finger& f = h.fingers()[0];
  EXPECT_EQ(f.name, "pad");
  EXPECT_EQ(f.links, (std::vector<int>{h.link_index("prox"), h.link_index("dist"), h.link_index("pad")}));
  EXPECT_EQ(f.dofs, (std::vector<int>{h.dof_index("j1"), h.dof_index("j2")}));
  // the pad faces where the tip moves when j2 flexes (+y axis, tip 5 cm below: +x... -x)
  EXPECT_NEAR((f.pad_normal_L - Eigen::Vector3d(-1, 0, 0)).norm(), 0.0, 1e-12);
  EXPECT_EQ(h.fingers()[1].name, "other");
  EXPECT_NEAR((h.fingers()[1].pad_normal_L - Eigen::Vector3d(1, 0, 0)).norm(), 0.0, 1e-12);
}

TEST(HandFingers, OnlyDeclaredFingersWithTheirPads) {
  FingerHint f = hint("index", "pad");
  f.tip_point_L = Eigen::Vector3d(0.001, 0, 0.002);
  f.pad_normal_L = Eigen::Vector3d(0, 0, -2);
  const HandModel h = load({f}, "palm").hand;
  ASSERT_EQ(h.fingers().size(), 1u);
  const Finger& x = h.fingers()[0];
  EXPECT_EQ(x.name, "index");
  EXPECT_EQ(x.tip_link, h.link_index("pad"));
  EXPECT_EQ(x.p_tip_L, Eigen::Vector3d(0.001, 0, 0.002));
  EXPECT_EQ(x.pad_normal_L, Eigen::Vector3d(0, 0, -1));
  EXPECT_EQ(x.links, (std::vector<int>{h.link_index("prox"), h.link_index("dist"), h.link_index("pad")}));
  EXPECT_EQ(h.finger_index("other"), -1);  // a leaf not declared is just a link
  // the declared pad is part of the model's identity
  FingerHint g = f;
  g.pad_normal_L = Eigen::Vector3d(1, 0, 0);
  EXPECT_NE(load({g}, "palm").hand.hash(), h.hash());
}

TEST(HandFingers, DeclaredLinksReplaceTheChain) {
  FingerHint f = hint("index", "dist");
  f.links = {"dist", "pad"};
  const HandModel h = load({f}).hand;
  EXPECT_EQ(h.fingers()[0].links, (std::vector<int>{h.link_index("pad"), h.link_index("dist")}));
  EXPECT_EQ(h.fingers()[0].dofs, (std::vector<int>{0, 1}));
  // undeclared: the tip point is the first sphere's centre, as without declarations
  EXPECT_EQ(h.fingers()[0].p_tip_L, Eigen::Vector3d(0, 0, -0.04));
}

TEST(HandFingers, BadDeclarationsAreErrors) {
  EXPECT_EQ(load_error({hint("index", "pda")}),
            "plate.urdf: error: hand.fingers.index.tip_link: tip link 'pda' is not a link of hand 'plate_hand'; did "
            "you mean `pad`?");
  EXPECT_EQ(load_error({hint("index", "plate")}),
            "plate.urdf: error: hand.fingers.index.tip_link: link 'plate' is part of the palm ('world' and the "
            "links fixed to it); a fingertip moves");
  EXPECT_EQ(load_error({hint("index", "other")}, "prox"),
            "plate.urdf: error: hand.fingers.index.tip_link: link 'other' is not reachable from the palm link 'prox'");
  EXPECT_EQ(load_error({hint("index", "pad")}, "dist"),
            "plate.urdf: error: hand.fingers.index.tip_link: link 'pad' is part of the palm ('dist' and the links "
            "fixed to it); a fingertip moves");
  EXPECT_EQ(load_error({hint("a", "other")}, "dist"),
            "plate.urdf: error: hand.fingers.a.tip_link: link 'other' is not reachable from the palm link 'dist'");
  FingerHint zero = hint("index", "pad");
  zero.pad_normal_L = Eigen::Vector3d::Zero();
  EXPECT_EQ(load_error({zero}), "plate.urdf: error: hand.fingers.index.pad_normal: expected a non-zero direction "
                                "[x, y, z], got [0, 0, 0]");
  EXPECT_EQ(load_error({hint("index", "pad"), hint("index", "other")}),
            "plate.urdf: error: hand.fingers.index: finger 'index' is declared more than once");
  EXPECT_EQ(load_error({hint("index", "pad"), hint("middle", "dist")}),
            "plate.urdf: error: hand.fingers.middle.tip_link: link 'prox' is already a link of finger 'index'");
  FingerHint palm_link = hint("index", "pad");
  palm_link.links = {"plate"};
  EXPECT_EQ(load_error({palm_link}),
            "plate.urdf: error: hand.fingers.index.links: link 'plate' is part of the palm, not of a finger");
  palm_link.links = {"nope"};
  EXPECT_EQ(load_error({palm_link}), "plate.urdf: error: hand.fingers.index.links: unknown link 'nope'");
  palm_link.links = {"dist", "dist"};
  EXPECT_EQ(load_error({palm_link}), "plate.urdf: error: hand.fingers.index.links: link 'dist' is listed twice");
  EXPECT_EQ(load_error({}, "palmm"), "plate.urdf: error: hand.palm_link: unknown link 'palmm'; did you mean `palm`?");
}

TEST(HandFingers, ADeclarationIsReportedWhereTheSceneWroteIt) {
  FingerHint f = hint("index", "nowhere");
  f.loc = {"scene.yaml", 7, 7};
  EXPECT_EQ(load_error({f}).rfind("scene.yaml:7:7: error: hand.fingers.index.tip_link: tip link 'nowhere'", 0), 0u);
}

// --- a public hand: SimLab's Allegro (no <inertial>, effort 0, fingers along +z) ---

TEST(HandFingers, AllegroLoadsWithDeclaredTipsAndTheAssumedMasses) {
  DEXPHASE_REQUIRE_SHARED_HANDS();
  Diagnostics w;
  HandLoadOptions o;
  o.warnings = &w;
  for (const auto& [name, tip] : std::vector<std::pair<std::string, std::string>>{
           {"index", "link_3.0_tip"}, {"middle", "link_7.0_tip"}, {"ring", "link_11.0_tip"}, {"thumb", "link_15.0_tip"}})
    o.fingers.push_back(hint(name, tip));
  const HandModel h =
      HandModel::from_urdf_file(test::shared_hand("allegro_simlab/allegro_hand_description_right.urdf"), o);
  EXPECT_EQ(h.dof(), 16);
  ASSERT_EQ(h.fingers().size(), 4u);
  EXPECT_EQ(h.fingers()[3].name, "thumb");
  EXPECT_EQ(h.fingers()[0].dofs, (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(w.error_count(), 0u);
  ASSERT_EQ(w.warning_count(), 2u);
  const std::string inertia = w.items()[0].message, effort = w.items()[1].message;
  EXPECT_EQ(w.items()[0].path, "hand.link.link_0.0.inertial");
  EXPECT_EQ(inertia.rfind("20 moving links have no <inertial> (or a mass of 0); assumed a density of 1000 kg/m^3 "
                          "(hand.default_density) over the collision geometry of link_0.0 (8.84 g), ",
                          0),
            0u)
      << inertia;
  EXPECT_EQ(w.items()[1].path, "hand.joint.joint_0.0.limit");
  EXPECT_EQ(effort.rfind("16 joints have an effort limit of 0", 0), 0u) << effort;
  for (const Link& l : h.links())
    if (l.parent_joint >= 0) {
      EXPECT_GT(l.inertial.mass_kg, 0.0) << l.name;
    }
  // the pads face where the tips move as the fingers flex: a unit vector across the finger
  for (const Finger& f : h.fingers()) EXPECT_NEAR(f.pad_normal_L.norm(), 1.0, 1e-12) << f.name;
}

}  // namespace
}  // namespace dexphase::control
