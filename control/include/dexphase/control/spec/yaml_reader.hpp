// Reading YAML maps with locations and collected errors. Shared by the scene loader and
// by every plugin factory (features, control laws, trajectories, actions, constraints),
// so that all of them report `FILE:LINE:COL: error: PATH: message` the same way.
//
//   YamlReader r(node, "task.events.contact_left", file, diags);
//   double p = r.number("preparatory", 0.5, {.min = 0.0, .max = 1.0});
//   r.finish();  // unknown keys are errors, with the nearest known key suggested
#pragma once

#include <yaml-cpp/yaml.h>

#include <Eigen/Core>
#include <cstddef>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "dexphase/control/spec/diagnostics.hpp"

namespace dexphase::control {

// Location of a YAML node in `file` (yaml-cpp marks are 0-based; these are 1-based).
SourceLoc loc_of(const YAML::Node& node, const std::string& file);

struct Range {
  std::optional<double> min;  // inclusive
  std::optional<double> max;  // inclusive
  bool positive = false;      // strictly > 0

  static Range any() { return {}; }
  static Range at_least(double lo) { return {lo, std::nullopt, false}; }
  static Range at_most(double hi) { return {std::nullopt, hi, false}; }
  static Range between(double lo, double hi) { return {lo, hi, false}; }
  static Range positive_only() { return {std::nullopt, std::nullopt, true}; }
  static Range positive_at_most(double hi) { return {std::nullopt, hi, true}; }  // (0, hi]
};

// What a number in `r` is, as the diagnostics say it: "a number in [0, 1]", "a number > 0".
std::string describe_range(const Range& r);

// Upper bounds shared by every reader of durations and rates, so that no scene makes a
// run allocate without bound or spin without end (docs/scene-format.md, "Numbers").
inline constexpr double kMaxDurationS = 86400.0;         // durations, timeouts, times: at most a day
inline constexpr double kMinControlRateHz = 1.0;
inline constexpr double kMaxControlRateHz = 100000.0;
inline constexpr double kMaxRateHz = 1000000.0;          // physics, sensor sampling, bandwidths, cut-offs

// Ranges of durations (> 0) and of times (>= 0), both bounded by kMaxDurationS.
inline Range duration_range() { return Range::positive_at_most(kMaxDurationS); }
inline Range time_range() { return Range::between(0.0, kMaxDurationS); }
inline Range rate_range() { return Range::positive_at_most(kMaxRateHz); }

// How a YAML scalar reads as a number. Every number of a scene must be finite: `.nan`,
// `.inf` and values that overflow a double are refused wherever they sit.
enum class NumberRead { kOk, kNotFinite, kNotANumber };
NumberRead read_number(const YAML::Node& node, double& out);
// "expected WHAT, got "x"" with, for a non-finite value, the rule that it broke.
std::string number_error(const YAML::Node& node, const std::string& what);

// Names a scene declares: letters, digits, `_` and `-` (not first), at most 64 characters.
inline constexpr std::size_t kMaxNameLength = 64;
inline constexpr const char* kNameRule =
    "1 to 64 letters, digits, `_` or `-` (not first): the name becomes a signals.csv column, a --set path "
    "segment and part of file names";
// Why `name` breaks that rule ("character 3 is `,`"), or empty when it does not.
std::string name_problem(const std::string& name);

class YamlReader {
 public:
  // `node` must be a map (a diagnostic is added when it is not, and every read then
  // returns its default).
  YamlReader(const YAML::Node& node, std::string path, std::string file, Diagnostics& diags);

  bool valid() const { return valid_; }
  bool has(const std::string& key) const;
  const YAML::Node& node() const { return node_; }
  const std::string& path() const { return path_; }
  const std::string& file() const { return file_; }
  Diagnostics& diags() const { return *diags_; }
  SourceLoc loc() const { return loc_of(node_, file_); }
  SourceLoc loc(const std::string& key) const;
  std::string child_path(const std::string& key) const { return path_.empty() ? key : path_ + "." + key; }

  // Scalars. When the key is absent the default is returned; when it is present but of
  // the wrong type or out of range an error is added and the default returned.
  double number(const std::string& key, double def, Range range = {});
  std::optional<double> optional_number(const std::string& key, Range range = {});
  double required_number(const std::string& key, Range range = {});
  int integer(const std::string& key, int def, Range range = {});
  bool boolean(const std::string& key, bool def);
  std::string string(const std::string& key, const std::string& def = {});
  std::string required_string(const std::string& key);
  // A required name of an element the scene declares (object, obstacle, phase, event...):
  // it becomes a signals.csv column, a `--set` path segment and part of file names, so it
  // must satisfy kNameRule (an error otherwise).
  std::string required_name(const std::string& key);
  // One of `choices`; the error lists them.
  std::string choice(const std::string& key, const std::vector<std::string>& choices, const std::string& def);
  std::vector<double> numbers(const std::string& key, std::size_t expected_size = 0);  // 0: any size
  std::vector<std::string> strings(const std::string& key);
  Eigen::Vector3d vec3(const std::string& key, const Eigen::Vector3d& def);
  // A number held by `node`, which may sit anywhere (a value of a map of joint or finger
  // names, a list item): an error at the node, under `path`, when it is not a finite
  // number in `range`. `what` says what is expected ("a joint velocity (rad/s)").
  std::optional<double> number_at(const YAML::Node& node, const std::string& path, const std::string& what,
                                  Range range = {});
  // The child node (Null when absent); marks the key as read.
  YAML::Node child(const std::string& key);

  // Mark keys that are read elsewhere (e.g. `type`), so finish() accepts them.
  void accept(const std::string& key) { read_.insert(key); }
  // Report every key that was not read as unknown, suggesting the nearest known one.
  void finish();

  void error(const std::string& key, const std::string& message);
  void warning(const std::string& key, const std::string& message);

 private:
  YAML::Node get(const std::string& key);
  bool check_range(const std::string& key, double v, const Range& range);

  YAML::Node node_;
  std::string path_;
  std::string file_;
  Diagnostics* diags_;
  bool valid_ = true;
  std::set<std::string> read_;
};

// What one YAML document may hold. yaml-cpp 0.7 builds a heavy node per element and
// recurses once per level of nesting; these caps, checked while the text is parsed and
// before any node is built, keep a broken or hostile file quick and cheap to refuse.
struct ParseLimits {
  std::size_t max_bytes = std::size_t{16} << 20;  // 16 MiB
  int max_depth = 64;                             // maps and lists inside each other
  std::size_t max_elements = 100000;              // keys, values and list items
};

// Parses `text` (the contents of `file`) as one YAML document within `limits`. Returns
// the document, Null when the text holds none; or, after adding an error to `diags`
// (syntax, a second document, text outside any document, a limit passed), nothing.
// Use this, never YAML::LoadAll (it loops without end on a lone `,`) or YAML::Load
// (it ignores what follows the first document).
std::optional<YAML::Node> parse_yaml_document(const std::string& text, const std::string& file, Diagnostics& diags,
                                              const ParseLimits& limits = {});

// Edit distance, for "did you mean" suggestions.
std::size_t edit_distance(const std::string& a, const std::string& b);
// Up to `n` of `candidates` nearest to `word`, nearest first.
std::vector<std::string> nearest(const std::string& word, const std::vector<std::string>& candidates, std::size_t n = 3);
// "; did you mean `x`?" when the nearest candidate is close enough to be a typo of `word`
// (fewer edits than its length, and at most 2 or a third of its length); empty otherwise.
// Every "did you mean" of the loader, the checker and the registry comes from here.
std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates);

}  // namespace dexphase::control
