// Source locations and the diagnostics that loading and checking a scene produce.
//
// Every error about user input names the file, line and column, the element's path
// (`task.phases.Lift.timeout_s`) and what was expected. Loading collects all errors of a
// file before it gives up, so a user fixes a file in one pass.
#pragma once

#include <stdexcept>
#include <string>
#include <vector>

namespace dexphase::control {

// Where an element came from. line and col are 1-based; 0 means unknown.
struct SourceLoc {
  std::string file;
  int line = 0;
  int col = 0;

  // "file:line:col", or as much of it as is known.
  std::string str() const;
};

enum class Severity { kError, kWarning };

struct Diagnostic {
  Severity severity = Severity::kError;
  SourceLoc loc;
  std::string path;     // element path, e.g. "task.events.contact_left.commitment"
  std::string message;  // what is wrong and what was expected

  // "FILE:LINE:COL: error: PATH: message"
  std::string str() const;
};

// An ordered list of diagnostics.
class Diagnostics {
 public:
  void error(const SourceLoc& loc, std::string path, std::string message);
  void warning(const SourceLoc& loc, std::string path, std::string message);
  void add(Diagnostic d) { items_.push_back(std::move(d)); }
  void append(const Diagnostics& other);

  bool has_errors() const;
  std::size_t error_count() const;
  std::size_t warning_count() const;
  const std::vector<Diagnostic>& items() const { return items_; }
  bool empty() const { return items_.empty(); }

  // All diagnostics, one per line.
  std::string str() const;

 private:
  std::vector<Diagnostic> items_;
};

// Thrown when user input cannot be used; carries every diagnostic found.
class LoadError : public std::runtime_error {
 public:
  explicit LoadError(Diagnostics diagnostics);
  const Diagnostics& diagnostics() const { return diagnostics_; }

 private:
  Diagnostics diagnostics_;
};

}  // namespace dexphase::control
