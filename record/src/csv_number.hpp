// The numbers of signals.csv: a double in the shortest form that keeps a given number of
// significant digits, exactly as std::to_chars(first, last, v, std::chars_format::general,
// digits) (that is, printf's %.<digits>g) writes it, at a fraction of its cost. Private to
// dexphase::record.
#pragma once

namespace dexphase::record::detail {

// room format_general needs at `out` (it writes at most 24 characters: "-1.2345678901234567e-308",
// but may scribble up to 48)
constexpr int kNumberChars = 48;
// up to this many digits the fast path decides; beyond, std::to_chars does it all
constexpr int kMaxFastDigits = 15;

// Writes v (any double: nan, inf, subnormals included) at `out`, which has room for
// kNumberChars characters; returns the end. digits in [1, 17].
char* format_general(double v, int digits, char* out);

}  // namespace dexphase::record::detail
