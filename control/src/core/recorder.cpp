#include "dexphase/control/core/recorder.hpp"

namespace dexphase::control {

const char* to_string(RecordKind k) {
  switch (k) {
    case RecordKind::kCommit: return "commit";
    case RecordKind::kAlert: return "alert";
    case RecordKind::kStartupEnd: return "startup_end";
    case RecordKind::kViolation: return "violation";
    case RecordKind::kBudgetSpent: return "budget_spent";
    case RecordKind::kSafePhase: return "safe_phase";
    case RecordKind::kTaskEnd: return "task_end";
    case RecordKind::kAlertCancel: return "alert_cancel";
  }
  return "?";
}

}  // namespace dexphase::control
