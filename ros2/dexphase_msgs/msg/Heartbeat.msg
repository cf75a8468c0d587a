# Each side, 10 Hz (topic heartbeat; docs/hil.md): who is there and in which state. The
# DDS type dexphase_msgs::msg::dds_::Heartbeat_.

uint8 role                    # Hello.ROLE_*
uint64 session_id
uint64 count
int64 stamp_ns
uint8 state                   # HandState.STATE_*
uint64 commands_refused       # plant: commands it refused so far (every reason)
