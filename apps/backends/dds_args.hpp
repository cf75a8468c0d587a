// The DDS options that `run --backend dds`, `plant --transport dds` and `monitor` share:
// domain, topic prefix, Cyclone configuration (docs/hil.md).
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "dexphase/bridge/dds/dds_options.hpp"

namespace dexphase::apps {

struct DdsArgs {
  int domain = 0;
  std::string prefix = "dexphase/hand";
  std::string config;  // a Cyclone configuration file; empty: CYCLONEDDS_URI, else loopback only
  std::string security;  // DDS Security: this identity's directory; empty: DEXPHASE_DDS_SECURITY, else off
};

// --domain, --prefix, --dds-config, --security; `label` starts each help text (e.g. "backend dds: ").
void add_dds_options(CLI::App& sub, DdsArgs& args, const std::string& label = "");
// The bridge's options for these arguments (the rest at their defaults).
bridge::dds::DdsOptions dds_options(const DdsArgs& args);
// Empty when the security directory these arguments name (--security, else
// DEXPHASE_DDS_SECURITY) holds every file, readable; otherwise the error to print (exit 2):
// checked before any DDS entity is created.
std::string dds_security_problem(const DdsArgs& args);

}  // namespace dexphase::apps
