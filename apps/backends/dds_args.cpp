#include "backends/dds_args.hpp"

#include <cstdlib>

namespace dexphase::apps {

void add_dds_options(CLI::App& sub, DdsArgs& args, const std::string& label) {
  sub.add_option("--domain", args.domain, label + "DDS domain id")->default_val(0)->check(CLI::Range(0, 232));
  sub.add_option("--naming", args.naming,
                 label + "topic and type names: dexphase (<prefix>/NAME, dexphase::msg types) or ros2 "
                         "(rt/<namespace>/NAME, dexphase_msgs::msg::dds_ types, keyless, ROS 2 QoS; docs/hil.md); "
                         "default: the scene's dds.naming, else dexphase")
      ->check(CLI::IsMember({"dexphase", "ros2"}));
  sub.add_option("--prefix", args.prefix, label + "DDS topic prefix (dexphase naming)")->default_val("dexphase/hand");
  sub.add_option("--namespace", args.ros_namespace,
                 label + "ROS 2 namespace of the topics (ros2 naming): rt/<namespace>/hand_state ...; default: "
                         "the scene's dds.namespace, else dexphase");
  sub.add_option("--dds-config", args.config,
                 label + "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else the loopback configuration)");
  sub.add_option("--security", args.security,
                 label + "DDS Security: the directory of this participant's identity (identity_ca.pem, "
                         "permissions_ca.pem, governance.p7s, permissions.p7s, cert.pem, key.pem; docs/hil.md); "
                         "default: DEXPHASE_DDS_SECURITY, else off");
}

namespace {

// --security, else DEXPHASE_DDS_SECURITY; and which of the two it came from
std::string security_dir(const DdsArgs& args, std::string* source) {
  if (!args.security.empty()) {
    if (source) *source = "--security";
    return args.security;
  }
  const char* env = std::getenv("DEXPHASE_DDS_SECURITY");
  if (source) *source = "DEXPHASE_DDS_SECURITY";
  return env ? env : "";
}

std::string naming_of(const DdsArgs& args, const control::DdsSpec* scene) {
  if (!args.naming.empty()) return args.naming;
  return scene ? scene->naming : "dexphase";
}

std::string namespace_of(const DdsArgs& args, const control::DdsSpec* scene) {
  if (!args.ros_namespace.empty()) return args.ros_namespace;
  return scene ? scene->ros_namespace : "dexphase";
}

}  // namespace

bridge::dds::DdsOptions dds_options(const DdsArgs& args, const control::DdsSpec* scene) {
  bridge::dds::DdsOptions o;
  o.domain = args.domain;
  o.naming = naming_of(args, scene) == "ros2" ? bridge::dds::Naming::kRos2 : bridge::dds::Naming::kDexphase;
  o.ros_namespace = namespace_of(args, scene);
  o.prefix = args.prefix;
  if (!args.config.empty()) o.config = "file://" + args.config;
  o.security_dir = security_dir(args, nullptr);
  return o;
}

std::string dds_security_problem(const DdsArgs& args) {
  std::string source;
  bridge::dds::DdsOptions o;
  o.security_dir = security_dir(args, &source);
  return bridge::dds::security_problem(o, source);
}

std::string dds_naming_problem(const DdsArgs& args, const std::string& prog, const control::DdsSpec* scene) {
  // the naming's values are checked where they are read (CLI11, the scene loader)
  if (naming_of(args, scene) != "ros2") return {};
  const std::string ns = namespace_of(args, scene);
  const std::string problem = bridge::dds::ros_namespace_problem(ns);
  if (problem.empty()) return {};
  if (!args.ros_namespace.empty()) return prog + ": error: --namespace \"" + ns + "\": " + problem;
  const std::string where = scene && !scene->namespace_loc.file.empty() ? scene->namespace_loc.str() + ": " : "";
  return where + "error: dds.namespace: \"" + ns + "\": " + problem;
}

std::string dds_where(const bridge::dds::DdsOptions& options) {
  if (options.naming == bridge::dds::Naming::kRos2) return bridge::dds::topic_name(options, "*") + " (ROS 2 naming)";
  return options.prefix;
}

}  // namespace dexphase::apps
