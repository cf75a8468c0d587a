// Uses the installed headers and library: a c.d.f. built from YAML values (yaml-cpp
// comes with dexphase::control) and a one-joint hand from URDF (urdfdom is linked
// through the exported target).
#include <dexphase/control/core/cdf.hpp>
#include <dexphase/control/model/hand_model.hpp>
#include <yaml-cpp/yaml.h>

#include <cstdio>

int main() {
  const YAML::Node params = YAML::Load("{x0: 0.05, x1: 0.3}");
  const auto cdf = dexphase::control::Cdf::ramp(params["x0"].as<double>(), params["x1"].as<double>());
  std::printf("%s(0.175) = %.3f\n", cdf.describe().c_str(), cdf(0.175));

  const char* urdf = R"(<robot name="one_finger">
  <link name="palm"/>
  <link name="finger_tip">
    <inertial><mass value="0.01"/><inertia ixx="1e-6" ixy="0" ixz="0" iyy="1e-6" iyz="0" izz="1e-6"/></inertial>
  </link>
  <joint name="finger_joint" type="revolute">
    <parent link="palm"/><child link="finger_tip"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>)";
  const auto hand = dexphase::control::HandModel::from_urdf_string(urdf, "one_finger.urdf");
  std::printf("hand %s: %d dof, finger %s\n", hand.name().c_str(), hand.dof(),
              hand.fingers().empty() ? "-" : hand.fingers().front().name.c_str());
  return 0;
}
