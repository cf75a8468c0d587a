// The public robot-hand models beside the project (DEXPHASE_SHARED_DIR/hands, a CMake
// cache variable defaulting to ../shared). They are third-party data: tests read them in
// place. A test that needs them starts with DEXPHASE_REQUIRE_SHARED_HANDS(), which skips
// the test, printing why, only when the folder is absent.
#pragma once

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace dexphase::test {

inline std::string shared_hands_dir() { return std::string(DEXPHASE_SHARED_DIR) + "/hands"; }

// a file under hands/, e.g. shared_hand("leap_hand/robot.urdf")
inline std::string shared_hand(const std::string& relative) { return shared_hands_dir() + "/" + relative; }

inline bool shared_hands_present() { return std::filesystem::is_directory(shared_hands_dir()); }

}  // namespace dexphase::test

#define DEXPHASE_REQUIRE_SHARED_HANDS()                                                                 \
  do {                                                                                                  \
    if (!::dexphase::test::shared_hands_present())                                                      \
      GTEST_SKIP() << "the public hand models are not at " << ::dexphase::test::shared_hands_dir()       \
                   << " (set the CMake cache variable DEXPHASE_SHARED_DIR to the folder holding hands/)"; \
  } while (0)
