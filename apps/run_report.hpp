// What `dexphase run` prints and where it writes, whichever backend the hand is behind
// (the Bullet world, or a hand over DDS).
#pragma once

#include <ostream>
#include <string>

#include "dexphase/control/executive.hpp"

namespace dexphase::apps {

// runs/<scene>-<YYYYmmdd-HHMMSS>, relative to the current folder
std::string default_out_dir(const std::string& scene);
// "%8.3f s"
std::string seconds(double t);
// "%.*f"
std::string fixed(double v, int digits);
// the phase/event sequence, one line per record (commits, alerts, violations, spent
// budgets, the safe phase, the end)
void print_sequence(const control::Executive& exec, std::ostream& out);

}  // namespace dexphase::apps
