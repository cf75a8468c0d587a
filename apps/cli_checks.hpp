// Checks that several `dexphase` subcommands share: a CLI11 validator for whole-number
// options whose error states the range in a few characters, and the test that a name is
// safe to become a file or folder name.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

namespace dexphase::apps {

// A whole number in [lo, hi]: `--jobs 0` fails as "--jobs: 0 is not in 1..256", a
// non-integer as "--jobs: `x` is not a whole number in 1..256".
CLI::Validator whole_number_in(long long lo, long long hi);

// Empty when `name` may become a file or folder name as it is, else why not. A safe
// name is 1..128 characters of [A-Za-z0-9_.+-] and starts with a letter, digit or `_`:
// never `.`, `..`, a hidden name, a separator or a control character, and nothing that
// needs escaping in XML or a shell.
std::string unsafe_name_reason(const std::string& name);

// `text` with every byte outside printable ASCII shown as \xNN, for messages.
std::string printable(const std::string& text);

// The rule above in words, for error messages.
inline constexpr const char* kSafeNameRule =
    "1 to 128 of letters, digits, `_`, `.`, `+`, `-`, starting with a letter, digit or `_`";

}  // namespace dexphase::apps
