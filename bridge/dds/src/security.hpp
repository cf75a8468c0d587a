// Internal: DDS Security on a participant's QoS (dds_options.hpp: DdsOptions::security_dir).
#pragma once

#include "dds/dds.h"
#include "dexphase/bridge/dds/dds_options.hpp"

namespace dexphase::bridge::dds::detail {

// Adds the properties of the builtin security plugins and of the files in
// options.security_dir to `qos`; throws std::runtime_error (security_problem's text) when
// a file is missing or unreadable.
void set_security(dds_qos_t* qos, const DdsOptions& options);

// Once per process, after the first participant exists (its security plugins, if any,
// loaded): every DDS entity is deleted at exit, before OpenSSL frees its state
// (security.cpp says why).
void delete_dds_at_exit();

}  // namespace dexphase::bridge::dds::detail
