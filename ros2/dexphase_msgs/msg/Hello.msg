# Each side's description of the hand it was built for, at each handshake (topic hello;
# docs/hil.md, "Lifecycle and handshake"). The DDS type dexphase_msgs::msg::dds_::Hello_
# (keyless; the bridge's own naming keys it by role).

uint8 ROLE_CONTROLLER=0
uint8 ROLE_PLANT=1

uint8 role
uint64 session_id
uint64 nonce                  # fresh per handshake
uint64 peer_nonce             # controller: the plant's nonce it answers (0: an announcement)
uint32 protocol_version
string<=128 name
string<=64 hand_name
string<=32 hand_model_hash
uint16 joint_count
string<=63[32] joint_names    # the first joint_count, in q order
float64 control_rate_hz
uint16 dof
uint16 fingers
uint16 skin_per_tick
