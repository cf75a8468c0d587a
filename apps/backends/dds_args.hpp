// The DDS options that `run --backend dds`, `plant --transport dds` and `monitor` share:
// domain, topic prefix, Cyclone configuration (docs/hil.md).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "dexphase/bridge/dds/dds_options.hpp"
#include "dexphase/control/spec/scene_spec.hpp"

namespace dexphase::apps {

struct DdsArgs {
  int domain = 0;
  std::string naming;  // "dexphase" or "ros2"; empty: the scene's dds.naming, else dexphase
  std::string prefix = "dexphase/hand";
  std::string ros_namespace;  // --namespace; empty: the scene's dds.namespace, else "dexphase"
  std::string config;  // a Cyclone configuration file; empty: CYCLONEDDS_URI, else loopback only
  std::string security;  // DDS Security: this identity's directory; empty: DEXPHASE_DDS_SECURITY, else off
};

// --domain, --naming, --prefix, --namespace, --dds-config, --security; `label` starts each
// help text (e.g. "backend dds: ").
void add_dds_options(CLI::App& sub, DdsArgs& args, const std::string& label = "");
// The bridge's options for these arguments (the rest at their defaults); `scene`: a
// scene's `dds` keys, used where the arguments give no --naming or --namespace.
bridge::dds::DdsOptions dds_options(const DdsArgs& args, const control::DdsSpec* scene = nullptr);
// Empty when the naming and namespace these arguments (else the scene's keys) give are
// valid; otherwise the error to print (exit 2), naming the option or the scene key's place.
std::string dds_naming_problem(const DdsArgs& args, const std::string& prog, const control::DdsSpec* scene = nullptr);
// "dexphase/hand" or "rt/lab/hand1" (ROS 2 naming): where the topics are, for messages
std::string dds_where(const bridge::dds::DdsOptions& options);
// Empty when the security directory these arguments name (--security, else
// DEXPHASE_DDS_SECURITY) holds every file, readable; otherwise the error to print (exit 2):
// checked before any DDS entity is created.
std::string dds_security_problem(const DdsArgs& args);

}  // namespace dexphase::apps
