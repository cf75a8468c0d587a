// Reading a whole input file (a scene, a suite, a URDF) with a size limit, so that a
// wrong path or a huge file gets a clear message instead of an unbounded read.
#pragma once

#include <cstdint>
#include <string>

namespace dexphase::control {

// The size limit for scene, suite and URDF files: 16 MiB, far above any real one.
constexpr std::uintmax_t kMaxInputFileBytes = std::uintmax_t{16} << 20;

// Reads `path` into `text` when it is a regular file of at most `max_bytes`. Returns ""
// on success, else why not, to end a message: "no such file", "it is a directory, not a
// file", "it is 20971520 bytes, more than the limit of 16 MiB (16777216 bytes)", ...
std::string read_text_file(const std::string& path, std::string& text,
                           std::uintmax_t max_bytes = kMaxInputFileBytes);

// "16 MiB (16777216 bytes)": a limit, for messages.
std::string describe_bytes(std::uintmax_t bytes);

}  // namespace dexphase::control
