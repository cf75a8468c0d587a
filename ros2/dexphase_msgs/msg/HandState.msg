# The hand's state, hand -> controller, once per control period (topic hand_state;
# docs/hil.md). The DDS type dexphase_msgs::msg::dds_::HandState_ of
# bridge/dds/idl/dexphase_msgs.idl, member for member. SI units. Fixed-size arrays: the
# first `dof` (q, qd, tau), 3 * `fingers` (tip_force), `fingers` * `skin_per_tick`
# (skin_accel) and `fingers` (stress_rate) entries are used, the rest are 0.

uint8 STATE_INACTIVE=0
uint8 STATE_ACTIVE=1
uint8 STATE_STOPPING=2
uint8 STATE_FAULT=3

int64 stamp_ns                # the hand's clock at sampling (CLOCK_MONOTONIC of the hand side)
uint64 frame_seq              # frame counter
uint64 command_seq            # sequence_number of the last command applied when sampled (0: none)
uint64 session_id             # the active session (0: inactive)
uint8 state                   # STATE_*
uint16 dof
uint16 fingers
uint16 skin_per_tick
float64[32] q                 # rad or m, in the order of Hello.joint_names
float64[32] qd                # rad/s or m/s
float64[32] tau               # N m or N
float64[24] tip_force         # N, finger-major (x, y, z) in the tip link frame
float64[64] skin_accel        # m/s^2, finger-major, oldest sample first
float64[8] stress_rate        # kPa/s
