// The streaming topics' own serialisation (hand_state, hand_command): a Cyclone sertype
// whose samples (serdata) come from a preallocated pool and are serialised straight from
// the C structs of idl/dexphase_hand.idl. With it dds_write of a state or command does not
// allocate, so it runs on the tick thread (Cyclone's default serdata pools only samples up
// to 256 bytes; these are 1.3-1.6 kB).
//
// Wire format: exactly what idlc's type gives: type name dexphase::msg::HandState /
// dexphase::msg::HandCommand, keyless, written as XCDR1 little-endian (the C struct's
// x86-64 layout is the XCDR1 layout; padding is zeroed). Received samples may be XCDR1 or
// XCDR2 (plain, @final) in either byte order, as any Cyclone or ROS 2 program using the
// IDL writes them.
#pragma once

#include <cstddef>
#include <cstdint>

#include "dds/dds.h"
#include "dexphase_hand.h"

namespace dexphase::bridge::dds {

enum class StreamKind { kState, kCommand };

// A topic `name` of the stream's type on `participant` with the pooled sertype (not
// realtime), named `type_name` on the wire (null: dexphase::msg::HandState or
// dexphase::msg::HandCommand; ROS 2 naming gives dexphase_msgs::msg::dds_::HandState_ ...,
// the same layout). Throws std::runtime_error with Cyclone's message.
dds_entity_t create_stream_topic(dds_entity_t participant, StreamKind kind, const char* name,
                                 const char* type_name = nullptr);

// The QoS data representation our stream writers offer (XCDR1) and readers accept (XCDR1,
// XCDR2), set on `qos`.
void set_stream_representation(dds_qos_t* qos, bool writer);

// Samples that found the pool empty and went to the heap (0 in a healthy process).
std::uint64_t stream_pool_misses();

// --- the codec itself (pure; realtime) ---
// Serialised size including the 4-byte encoding header: 4 + sizeof the struct.
std::size_t stream_cdr_size(StreamKind kind);
// Write the XCDR1 little-endian payload of `sample` (a dexphase_msg_HandState or
// dexphase_msg_HandCommand) into `out` (at least stream_cdr_size bytes); returns the size.
std::size_t stream_serialize(StreamKind kind, const void* sample, unsigned char* out);
// Read a payload (XCDR1/XCDR2, either byte order) into `sample`; false when the encoding
// is unknown or the size does not match the type.
bool stream_deserialize(StreamKind kind, const unsigned char* in, std::size_t size, void* sample);

}  // namespace dexphase::bridge::dds
