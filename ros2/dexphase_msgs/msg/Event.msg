# The controller's event record (topic events; docs/hil.md, "Watching a session"):
# commits, alerts, startup ends, violations, spent budgets, the safe phase, the task's end.
# The DDS type dexphase_msgs::msg::dds_::Event_. Empty names are not set.

uint8 KIND_COMMIT=0
uint8 KIND_ALERT=1
uint8 KIND_STARTUP_END=2
uint8 KIND_VIOLATION=3
uint8 KIND_BUDGET_SPENT=4
uint8 KIND_SAFE_PHASE=5
uint8 KIND_TASK_END=6
uint8 KIND_ALERT_CANCEL=7

uint64 session_id
int64 t_ns                    # session time
uint8 kind                    # KIND_*
string<=63 event_name
string<=63 phase_name
string<=63 to_name            # commits: the phase entered or "outcome:NAME"; task end: the outcome
float64 confidence
float64 value                 # violations: the measured quantity
float64 limit                 # violations: the limit passed
string<=63 constraint_name    # violations
bool hard                     # violations: the hard limit (else the soft one)
string<=255 reason            # safe phase: why (watchdog, operator stop, fault)
