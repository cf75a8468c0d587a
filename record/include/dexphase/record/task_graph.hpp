// The phase/event diagram of a task, as Graphviz DOT, in the notation of Figure 1 of
// Hyde, Tremblay and Cutkosky 1995:
//
//   - action phases are circles; terminal phases are double circles labelled with the
//     outcome they report;
//   - events are labelled arcs (the event name, "(x N)" when the arc has a retry budget
//     of N; the arc taken once the budget is spent is dashed and says "(exhausted)");
//   - manager phases are boxes (`subgraph cluster_<phase>`) around their sub-chains;
//     parallel sub-chains are side-by-side boxes (`cluster_<phase>__<chain>`), each with
//     an entry marker (a point) and its outcome targets (small plaintext nodes);
//   - a manager's exits (outcome event -> next phase) leave from its box (compound
//     arcs through an invisible anchor node named like the manager).
//
// The output depends on the TaskSpec only (declaration order), so it is deterministic
// and diffable. Render it with `dot -Tsvg` (or `dexphase graph`).
#pragma once

#include <string>

#include "dexphase/control/spec/task_spec.hpp"

namespace dexphase::record {

using control::TaskSpec;


// DOT text of `task`. Never throws for a malformed task: an exit to an unknown phase is
// drawn to a dashed node labelled "(unknown)", phases in no chain are drawn outside the
// root's box, and a manager that (directly or not) contains itself is drawn once.
std::string task_to_dot(const TaskSpec& task);

}  // namespace dexphase::record
