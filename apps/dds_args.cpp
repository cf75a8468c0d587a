#include "dds_args.hpp"

namespace dexphase::apps {

void add_dds_options(CLI::App& sub, DdsArgs& args, const std::string& label) {
  sub.add_option("--domain", args.domain, label + "DDS domain id")->default_val(0)->check(CLI::Range(0, 232));
  sub.add_option("--prefix", args.prefix, label + "DDS topic prefix")->default_val("dexphase/hand");
  sub.add_option("--dds-config", args.config,
                 label + "Cyclone DDS configuration file (default: CYCLONEDDS_URI, else the loopback configuration)");
}

bridge::dds::DdsOptions dds_options(const DdsArgs& args) {
  bridge::dds::DdsOptions o;
  o.domain = args.domain;
  o.prefix = args.prefix;
  if (!args.config.empty()) o.config = "file://" + args.config;
  return o;
}

}  // namespace dexphase::apps
