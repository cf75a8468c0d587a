#include "dexphase/control/spec/diagnostics.hpp"

#include <algorithm>
#include <sstream>

namespace dexphase::control {

std::string SourceLoc::str() const {
  std::string out = file.empty() ? std::string("<input>") : file;
  if (line > 0) {
    out += ":" + std::to_string(line);
    if (col > 0) out += ":" + std::to_string(col);
  }
  return out;
}

std::string Diagnostic::str() const {
  std::ostringstream os;
  os << loc.str() << ": " << (severity == Severity::kError ? "error" : "warning") << ": ";
  if (!path.empty()) os << path << ": ";
  os << message;
  return os.str();
}

void Diagnostics::error(const SourceLoc& loc, std::string path, std::string message) {
  items_.push_back({Severity::kError, loc, std::move(path), std::move(message)});
}

void Diagnostics::warning(const SourceLoc& loc, std::string path, std::string message) {
  items_.push_back({Severity::kWarning, loc, std::move(path), std::move(message)});
}

void Diagnostics::append(const Diagnostics& other) {
  items_.insert(items_.end(), other.items_.begin(), other.items_.end());
}

bool Diagnostics::has_errors() const { return error_count() > 0; }

std::size_t Diagnostics::error_count() const {
  return static_cast<std::size_t>(std::count_if(
      items_.begin(), items_.end(), [](const Diagnostic& d) { return d.severity == Severity::kError; }));
}

std::size_t Diagnostics::warning_count() const { return items_.size() - error_count(); }

std::string Diagnostics::str() const {
  std::string out;
  for (const auto& d : items_) out += d.str() + "\n";
  return out;
}

namespace {
std::string first_line(const Diagnostics& d) {
  for (const auto& item : d.items())
    if (item.severity == Severity::kError) return item.str();
  return "invalid input";
}
}  // namespace

LoadError::LoadError(Diagnostics diagnostics)
    : std::runtime_error(first_line(diagnostics)), diagnostics_(std::move(diagnostics)) {}

}  // namespace dexphase::control
