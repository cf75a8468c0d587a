#include "backends/dds_args.hpp"

#include <cstdlib>

namespace dexphase::apps {

void add_dds_options(CLI::App& sub, DdsArgs& args, const std::string& label) {
  sub.add_option("--domain", args.domain, label + "DDS domain id")->default_val(0)->check(CLI::Range(0, 232));
  sub.add_option("--prefix", args.prefix, label + "DDS topic prefix")->default_val("dexphase/hand");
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

}  // namespace

bridge::dds::DdsOptions dds_options(const DdsArgs& args) {
  bridge::dds::DdsOptions o;
  o.domain = args.domain;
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

}  // namespace dexphase::apps
