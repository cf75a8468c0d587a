# Session control, both sides (topic session; docs/hil.md). The DDS type
# dexphase_msgs::msg::dds_::Session_. `from_role` is the bridge's `from` (a Python keyword,
# which rosidl cannot name), in the same place: names are not on the wire.

uint8 KIND_ACTIVATE=0
uint8 KIND_ACCEPT=1
uint8 KIND_REFUSE=2
uint8 KIND_STOP=3

uint8 kind
uint8 from_role               # Hello.ROLE_*
uint64 session_id
string<=1023 reason
