# Controller -> hand, once per control period while a session is active (topic
# hand_command; docs/hil.md): tau = tau_ff + kp (q_des - q) + kd (qd_des - qd) per joint,
# the first `dof` entries. The DDS type dexphase_msgs::msg::dds_::HandCommand_.

int64 stamp_ns                # the controller's session time
uint64 sequence_number
uint64 session_id             # the hand ignores commands of other sessions
uint16 dof
float64[32] tau_ff            # N m or N
float64[32] q_des             # rad or m
float64[32] qd_des            # rad/s or m/s
float64[32] kp                # N m/rad
float64[32] kd                # N m s/rad
uint64 marks                  # the task's world marks: bit i set from the tick world anchor i happened (docs/hil.md)
