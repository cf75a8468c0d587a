#include "dexphase/control/spec/yaml_reader.hpp"

#include <yaml-cpp/depthguard.h>
#include <yaml-cpp/eventhandler.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "dexphase/control/spec/text_file.hpp"

namespace dexphase::control {

SourceLoc loc_of(const YAML::Node& node, const std::string& file) {
  SourceLoc loc;
  loc.file = file;
  if (node.IsDefined()) {
    const YAML::Mark m = node.Mark();
    if (m.line >= 0) {
      loc.line = m.line + 1;
      loc.col = m.column + 1;
    }
  }
  return loc;
}

std::string describe_range(const Range& r) {
  std::ostringstream os;
  if (r.positive && r.max) {
    os << "a number in (0, " << *r.max << "]";
    return os.str();
  }
  if (r.positive) return "a number > 0";
  if (r.min && r.max) {
    os << "a number in [" << *r.min << ", " << *r.max << "]";
  } else if (r.min) {
    os << "a number >= " << *r.min;
  } else if (r.max) {
    os << "a number <= " << *r.max;
  } else {
    os << "a number";
  }
  return os.str();
}

namespace {

std::string shown(const YAML::Node& n) {
  if (n.IsScalar()) return "\"" + n.Scalar() + "\"";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  if (n.IsNull()) return "nothing";
  return "an undefined value";
}

bool parse_double(const YAML::Node& n, double& out) { return read_number(n, out) == NumberRead::kOk; }

// --- bounded parsing ---

// a limit passed, or text outside any document: parsing stops at once
struct Refusal {
  YAML::Mark mark;
  std::string message;
};

std::string nesting_message(int max_depth) {
  return "nesting deeper than " + std::to_string(max_depth) + " levels (maps and lists inside each other); expected at most " +
         std::to_string(max_depth);
}

// Counts elements and levels while yaml-cpp parses, building no node, and notes where
// each document starts: yaml-cpp parses a token that cannot start a node (a lone `,`)
// as an empty document without consuming it, so a document that starts where the one
// before it started means the parser is stuck there.
class Census final : public YAML::EventHandler {
 public:
  explicit Census(const ParseLimits& limits) : limits_(limits) {}

  void OnDocumentStart(const YAML::Mark& mark) override {
    doc_start = mark;
    first_node = YAML::Mark::null_mark();
  }
  void OnDocumentEnd() override {}
  void OnNull(const YAML::Mark& mark, YAML::anchor_t) override { element(mark); }
  void OnAlias(const YAML::Mark& mark, YAML::anchor_t) override { element(mark); }
  void OnScalar(const YAML::Mark& mark, const std::string&, YAML::anchor_t, const std::string&) override {
    element(mark);
  }
  void OnSequenceStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    enter(mark);
  }
  void OnSequenceEnd() override { --depth_; }
  void OnMapStart(const YAML::Mark& mark, const std::string&, YAML::anchor_t, YAML::EmitterStyle::value) override {
    enter(mark);
  }
  void OnMapEnd() override { --depth_; }

  YAML::Mark doc_start;                             // the current document's first token
  YAML::Mark first_node = YAML::Mark::null_mark();  // and its first element

 private:
  void element(const YAML::Mark& mark) {
    if (first_node.is_null()) first_node = mark;
    if (++elements_ > limits_.max_elements)
      throw Refusal{mark, "more than " + std::to_string(limits_.max_elements) +
                              " elements (keys, values and list items); expected at most " +
                              std::to_string(limits_.max_elements)};
  }
  void enter(const YAML::Mark& mark) {
    element(mark);
    if (++depth_ > limits_.max_depth) throw Refusal{mark, nesting_message(limits_.max_depth)};
  }

  const ParseLimits& limits_;
  std::size_t elements_ = 0;
  int depth_ = 0;
};

// what stands at `mark`, for a message about a token the parser could not use
std::string stray_message(const std::string& text, const YAML::Mark& mark) {
  const std::size_t at = mark.pos >= 0 ? static_cast<std::size_t>(mark.pos) : text.size();
  if (at >= text.size()) return "YAML syntax error: unexpected text";
  std::size_t end = at + 1;
  while (end < text.size() && end - at < 12 && text[end] != '\n' && text[end] != ' ') ++end;
  std::string msg = "YAML syntax error: unexpected `" + text.substr(at, end - at) + "`";
  if (text[at] == ',') msg += "; a comma separates items only inside [...] or {...}";
  return msg;
}

}  // namespace

std::optional<YAML::Node> parse_yaml_document(const std::string& text, const std::string& file, Diagnostics& diags,
                                              const ParseLimits& limits) {
  const auto at = [&](const YAML::Mark& m) {
    return m.is_null() ? SourceLoc{file, 0, 0} : SourceLoc{file, m.line + 1, m.column + 1};
  };
  if (text.size() > limits.max_bytes) {
    diags.error(at(YAML::Mark::null_mark()), "",
                "the document is " + std::to_string(text.size()) + " bytes, more than the limit of " +
                    describe_bytes(limits.max_bytes));
    return std::nullopt;
  }
  try {
    // first a census of the whole stream, then (only when it passes) the tree
    std::istringstream in(text);
    YAML::Parser parser(in);
    Census census(limits);
    int documents = 0;
    int last_start = -1;
    YAML::Mark second = YAML::Mark::null_mark();
    while (parser.HandleNextDocument(census)) {
      if (census.doc_start.pos == last_start) throw Refusal{census.doc_start, stray_message(text, census.doc_start)};
      last_start = census.doc_start.pos;
      if (++documents == 2) second = census.first_node.is_null() ? census.doc_start : census.first_node;
    }
    if (documents > 1) {
      diags.error(at(second), "", "expected one YAML document, got " + std::to_string(documents));
      return std::nullopt;
    }
    return YAML::Load(text);
  } catch (const Refusal& r) {
    diags.error(at(r.mark), "", r.message);
  } catch (const YAML::DeepRecursion& e) {
    diags.error(at(e.mark), "", nesting_message(std::min(limits.max_depth, e.depth() - 1)));
  } catch (const YAML::Exception& e) {
    diags.error(at(e.mark), "", "YAML syntax error: " + e.msg);
  }
  return std::nullopt;
}

NumberRead read_number(const YAML::Node& n, double& out) {
  if (!n.IsDefined() || !n.IsScalar() || n.Scalar().empty()) return NumberRead::kNotANumber;
  // yaml-cpp reads "1e3", ".inf", ".nan"; booleans and words throw
  double v = 0.0;
  try {
    v = n.as<double>();
  } catch (const YAML::Exception&) {
    return NumberRead::kNotANumber;
  }
  if (!std::isfinite(v)) return NumberRead::kNotFinite;
  out = v;
  return NumberRead::kOk;
}

std::string number_error(const YAML::Node& n, const std::string& what) {
  double v = 0.0;
  const bool non_finite = read_number(n, v) == NumberRead::kNotFinite;
  return "expected " + what + ", got " + shown(n) + (non_finite ? " (every number must be finite)" : "");
}

YamlReader::YamlReader(const YAML::Node& node, std::string path, std::string file, Diagnostics& diags)
    : node_(node), path_(std::move(path)), file_(std::move(file)), diags_(&diags) {
  if (!node_.IsDefined() || node_.IsNull()) {
    // an absent map reads as empty: every value takes its default
    node_ = YAML::Node(YAML::NodeType::Map);
    return;
  }
  if (!node_.IsMap()) {
    valid_ = false;
    diags_->error(loc_of(node, file_), path_, "expected a map, got " + shown(node));
  }
}

bool YamlReader::has(const std::string& key) const {
  return valid_ && node_[key].IsDefined() && !node_[key].IsNull();
}

SourceLoc YamlReader::loc(const std::string& key) const {
  if (valid_ && node_[key].IsDefined()) return loc_of(node_[key], file_);
  return loc_of(node_, file_);
}

YAML::Node YamlReader::get(const std::string& key) {
  read_.insert(key);
  // absent and empty (`key:`) read alike: as an undefined node
  if (!valid_) return YAML::Node(YAML::NodeType::Undefined);
  YAML::Node n = node_[key];
  if (!n.IsDefined() || n.IsNull()) return YAML::Node(YAML::NodeType::Undefined);
  return n;
}

void YamlReader::error(const std::string& key, const std::string& message) {
  diags_->error(loc(key), key.empty() ? path_ : child_path(key), message);
}

void YamlReader::warning(const std::string& key, const std::string& message) {
  diags_->warning(loc(key), key.empty() ? path_ : child_path(key), message);
}

bool YamlReader::check_range(const std::string& key, double v, const Range& range) {
  const bool ok = (!range.positive || v > 0.0) && (!range.min || v >= *range.min) && (!range.max || v <= *range.max);
  if (!ok) {
    std::ostringstream os;
    os << "expected " << describe_range(range) << ", got " << v;
    error(key, os.str());
  }
  return ok;
}

double YamlReader::number(const std::string& key, double def, Range range) {
  auto v = optional_number(key, range);
  return v ? *v : def;
}

std::optional<double> YamlReader::optional_number(const std::string& key, Range range) {
  YAML::Node n = get(key);
  if (!n.IsDefined()) return std::nullopt;
  double v = 0.0;
  if (!parse_double(n, v)) {
    error(key, number_error(n, describe_range(range)));
    return std::nullopt;
  }
  if (!check_range(key, v, range)) return std::nullopt;
  return v;
}

std::optional<double> YamlReader::number_at(const YAML::Node& n, const std::string& path, const std::string& what,
                                            Range range) {
  double v = 0.0;
  const bool any = !range.positive && !range.min && !range.max;
  const std::string expected = any ? what : what + ", " + describe_range(range);
  if (!parse_double(n, v)) {
    diags_->error(loc_of(n, file_), path, number_error(n, expected));
    return std::nullopt;
  }
  const bool ok = (!range.positive || v > 0.0) && (!range.min || v >= *range.min) && (!range.max || v <= *range.max);
  if (!ok) {
    std::ostringstream os;
    os << "expected " << expected << ", got " << v;
    diags_->error(loc_of(n, file_), path, os.str());
    return std::nullopt;
  }
  return v;
}

double YamlReader::required_number(const std::string& key, Range range) {
  if (!has(key)) {
    read_.insert(key);
    if (valid_) error("", "missing required key `" + key + "` (" + describe_range(range) + ")");
    return range.min ? *range.min : 0.0;
  }
  return number(key, range.min ? *range.min : 0.0, range);
}

int YamlReader::integer(const std::string& key, int def, Range range) {
  YAML::Node n = get(key);
  if (!n.IsDefined()) return def;
  int v = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
    v = n.as<int>();
  } catch (const YAML::Exception&) {
    error(key, "expected a whole number, got " + shown(n));
    return def;
  }
  if (!check_range(key, v, range)) return def;
  return v;
}

bool YamlReader::boolean(const std::string& key, bool def) {
  YAML::Node n = get(key);
  if (!n.IsDefined()) return def;
  try {
    if (!n.IsScalar()) throw YAML::Exception(YAML::Mark(), "");
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    error(key, "expected true or false, got " + shown(n));
    return def;
  }
}

std::string YamlReader::string(const std::string& key, const std::string& def) {
  YAML::Node n = get(key);
  if (!n.IsDefined()) return def;
  if (!n.IsScalar()) {
    error(key, "expected a string, got " + shown(n));
    return def;
  }
  return n.Scalar();
}

std::string YamlReader::required_string(const std::string& key) {
  if (!has(key)) {
    read_.insert(key);
    if (valid_) error("", "missing required key `" + key + "`");
    return {};
  }
  return string(key);
}

std::string name_problem(const std::string& name) {
  if (name.empty()) return "it is empty";
  if (name.size() > kMaxNameLength)
    return "it is " + std::to_string(name.size()) + " characters long, more than " + std::to_string(kMaxNameLength);
  for (std::size_t i = 0; i < name.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    if (std::isalnum(c) || c == '_' || (c == '-' && i > 0)) continue;
    char shown_char[8];
    if (c < 0x20 || c >= 0x7f)
      std::snprintf(shown_char, sizeof shown_char, "\\x%02x", c);
    else
      std::snprintf(shown_char, sizeof shown_char, "`%c`", c);
    return std::string("character ") + std::to_string(i + 1) + " is " + shown_char;
  }
  return {};
}

std::string YamlReader::required_name(const std::string& key) {
  std::string v = required_string(key);
  if (v.empty()) return v;
  if (const std::string why = name_problem(v); !why.empty()) {
    std::string printable;
    for (const char ch : v) printable += (static_cast<unsigned char>(ch) < 0x20 || ch == 0x7f) ? '?' : ch;
    error(key, "`" + printable + "` cannot be a name (" + why + "): expected " + kNameRule);
  }
  return v;
}

std::string YamlReader::choice(const std::string& key, const std::vector<std::string>& choices,
                               const std::string& def) {
  if (!has(key)) {
    read_.insert(key);
    return def;
  }
  const std::string v = string(key, def);
  if (std::find(choices.begin(), choices.end(), v) != choices.end()) return v;
  std::string list;
  for (const auto& c : choices) list += (list.empty() ? "" : ", ") + c;
  error(key, "expected one of " + list + ", got \"" + v + "\"");
  return def;
}

std::vector<double> YamlReader::numbers(const std::string& key, std::size_t expected_size) {
  YAML::Node n = get(key);
  std::vector<double> out;
  if (!n.IsDefined()) return out;
  const std::string what = expected_size ? "a list of " + std::to_string(expected_size) + " numbers" : "a list of numbers";
  if (!n.IsSequence()) {
    error(key, "expected " + what + ", got " + shown(n));
    return out;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    double v = 0.0;
    if (!parse_double(n[i], v)) {
      diags_->error(loc_of(n[i], file_), child_path(key) + "." + std::to_string(i),
                    number_error(n[i], "a number"));
      return {};
    }
    out.push_back(v);
  }
  if (expected_size && out.size() != expected_size) {
    error(key, "expected " + what + ", got " + std::to_string(out.size()));
    return {};
  }
  return out;
}

std::vector<std::string> YamlReader::strings(const std::string& key) {
  YAML::Node n = get(key);
  std::vector<std::string> out;
  if (!n.IsDefined()) return out;
  if (n.IsScalar()) return {n.Scalar()};  // a single name is a list of one
  if (!n.IsSequence()) {
    error(key, "expected a list of names, got " + shown(n));
    return out;
  }
  for (std::size_t i = 0; i < n.size(); ++i) {
    if (!n[i].IsScalar()) {
      diags_->error(loc_of(n[i], file_), child_path(key) + "." + std::to_string(i),
                    "expected a name, got " + shown(n[i]));
      continue;
    }
    out.push_back(n[i].Scalar());
  }
  return out;
}

Eigen::Vector3d YamlReader::vec3(const std::string& key, const Eigen::Vector3d& def) {
  if (!has(key)) {
    read_.insert(key);
    return def;
  }
  auto v = numbers(key, 3);
  if (v.size() != 3) return def;
  return {v[0], v[1], v[2]};
}

YAML::Node YamlReader::child(const std::string& key) { return get(key); }

void YamlReader::finish() {
  if (!valid_) return;
  std::vector<std::string> known(read_.begin(), read_.end());
  for (auto it = node_.begin(); it != node_.end(); ++it) {
    const std::string key = it->first.IsScalar() ? it->first.Scalar() : std::string("?");
    if (read_.count(key)) continue;
    diags_->error(loc_of(it->first, file_), child_path(key), "unknown key `" + key + "`" + did_you_mean(key, known));
  }
}

std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> prev(b.size() + 1), cur(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) prev[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    cur[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t sub = prev[j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      cur[j] = std::min({prev[j] + 1, cur[j - 1] + 1, sub});
    }
    std::swap(prev, cur);
  }
  return prev[b.size()];
}

std::string did_you_mean(const std::string& word, const std::vector<std::string>& candidates) {
  const std::vector<std::string> near = nearest(word, candidates, 1);
  if (near.empty()) return {};
  const std::size_t d = edit_distance(word, near[0]);
  if (d >= word.size() || d > std::max<std::size_t>(2, word.size() / 3)) return {};
  return "; did you mean `" + near[0] + "`?";
}

std::vector<std::string> nearest(const std::string& word, const std::vector<std::string>& candidates, std::size_t n) {
  std::vector<std::pair<std::size_t, std::string>> scored;
  for (const auto& c : candidates) scored.emplace_back(edit_distance(word, c), c);
  std::stable_sort(scored.begin(), scored.end(),
                   [](const auto& x, const auto& y) { return x.first < y.first; });
  std::vector<std::string> out;
  for (std::size_t i = 0; i < scored.size() && i < n; ++i) out.push_back(scored[i].second);
  return out;
}

}  // namespace dexphase::control
