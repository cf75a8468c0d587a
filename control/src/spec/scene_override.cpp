// `--set path=value`: overrides applied to the YAML tree of a scene before it is read,
// so that an overridden value goes through exactly the checks of a value in the file.
#include <algorithm>
#include <cctype>
#include <stdexcept>

#include "spec/scene_reading.hpp"

namespace dexphase::control {

namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

}  // namespace

Override parse_override(const std::string& text) {
  // the first `=` outside a quoted path segment
  std::size_t eq = std::string::npos;
  bool quoted = false;
  for (std::size_t i = 0; i < text.size() && eq == std::string::npos; ++i) {
    if (quoted && text[i] == '\\' && i + 1 < text.size()) ++i;
    else if (text[i] == '"') quoted = !quoted;
    else if (!quoted && text[i] == '=') eq = i;
  }
  if (eq == std::string::npos) eq = text.find('=');  // an unterminated quote: the path says so
  const std::string form = "expected PATH=VALUE (e.g. objects.object.mass=0.1), got \"" + text + "\"";
  if (eq == std::string::npos) throw std::invalid_argument(form);
  Override o{trim(text.substr(0, eq)), trim(text.substr(eq + 1))};
  if (o.path.empty() || o.value.empty()) throw std::invalid_argument(form);
  return o;
}

namespace scene {

namespace {

// Segments between dots. A segment in double quotes may hold dots (a joint named
// `joint_1.0`: hand.initial_q."joint_1.0"); inside the quotes `\"` is a quote and `\\`
// a backslash. `error`, when given, says what is malformed (an unterminated quote, or a
// quoted segment followed by something other than a dot).
std::vector<std::string> split_path(const std::string& path, std::string* error = nullptr) {
  std::vector<std::string> out(1);
  bool quoted = false, closed = false;  // in quotes; just after a closing quote
  for (std::size_t i = 0; i < path.size(); ++i) {
    const char c = path[i];
    if (quoted) {
      if (c == '\\' && i + 1 < path.size() && (path[i + 1] == '"' || path[i + 1] == '\\')) out.back() += path[++i];
      else if (c == '"') quoted = false, closed = true;
      else out.back() += c;
    } else if (c == '.') {
      out.emplace_back();
      closed = false;
    } else if (c == '"' && out.back().empty() && !closed) {
      quoted = true;
    } else {
      if (closed && error && error->empty())
        *error = "malformed path: a quoted segment must be followed by `.` or end the path (at character " +
                 std::to_string(i + 1) + ")";
      out.back() += c;
    }
  }
  if (quoted && error && error->empty()) *error = "malformed path: a quoted segment has no closing `\"`";
  return out;
}

bool parse_index(const std::string& s, std::size_t& out) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s)
    if (!std::isdigit(static_cast<unsigned char>(c))) return false;
  out = static_cast<std::size_t>(std::stoul(s));
  return true;
}

std::string list_paths(const std::vector<std::string>& paths) {
  std::string out;
  for (const auto& p : paths) out += (out.empty() ? "" : ", ") + p;
  return out.empty() ? "(none)" : out;
}

bool under(const std::string& path, const std::string& prefix) {
  if (path.size() < prefix.size() || path.compare(0, prefix.size(), prefix) != 0) return false;
  return path.size() == prefix.size() || path[prefix.size()] == '.';
}

// the element paths SceneSpec::visit declares
const FieldPaths& declared() {
  static const FieldPaths paths = [] {
    FieldPaths p;
    SceneSpec s;
    s.visit(p);
    return p;
  }();
  return paths;
}

// whether the first segments of `path` are the declared `pattern` (whose `*` stands for
// any one segment, a list item)
bool starts_with(const std::vector<std::string>& path, const std::vector<std::string>& pattern) {
  if (path.size() < pattern.size()) return false;
  for (std::size_t i = 0; i < pattern.size(); ++i)
    if (pattern[i] != FieldPaths::kItem && pattern[i] != path[i]) return false;
  return true;
}

// `pattern` with its `*` segments spelt as `path` spells them there
std::string spelt_as(const std::string& pattern, const std::vector<std::string>& path) {
  const std::vector<std::string> p = split_path(pattern);
  std::string out;
  for (std::size_t i = 0; i < p.size(); ++i)
    out = join_path(out, p[i] == FieldPaths::kItem && i < path.size() ? path[i] : p[i]);
  return out;
}

enum class Declared { kField, kOpen, kUnknown };

// kField: a declared field (`pattern` is its declaration, split); kOpen: a section or what
// lies in one, or a map or list of declared fields (the reader checks what it holds);
// kUnknown: no key of the scene format
Declared declared_as(const std::string& path, std::vector<std::string>& pattern) {
  const FieldPaths& d = declared();
  const std::vector<std::string> segments = split_path(path);
  for (const auto& f : d.fields) {
    std::vector<std::string> p = split_path(f);
    if (p.size() == segments.size() && starts_with(segments, p)) {
      pattern = std::move(p);
      return Declared::kField;
    }
  }
  for (const auto& s : d.sections)
    if (starts_with(segments, split_path(s))) return Declared::kOpen;
  // a map (or list) of declared fields, set whole: the first segments of a field
  for (const auto& f : d.fields) {
    std::vector<std::string> p = split_path(f);
    if (p.size() <= segments.size()) continue;
    p.resize(segments.size());
    if (starts_with(segments, p)) return Declared::kOpen;
  }
  return Declared::kUnknown;
}

// the declared paths, spelt for `path` (its list items by its own segments)
std::vector<std::string> declared_near(const std::string& path) {
  const std::vector<std::string> segments = split_path(path);
  std::vector<std::string> out;
  for (const auto* list : {&declared().fields, &declared().sections})
    for (const auto& p : *list) out.push_back(spelt_as(p, segments));
  return out;
}

// the item of `list` addressed by `segment`: its name (or feature), else its index
bool find_item(const YAML::Node& list, const std::string& segment, std::size_t& index) {
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node item = list[i];
    if (item_key(item, i) == segment) {
      index = i;
      return true;
    }
  }
  return parse_index(segment, index) && index < list.size();
}

// apply one override; false after an error
bool apply_one(YAML::Node& root, const Override& o, const std::string& origin, Diagnostics& diags,
               AppliedOverride& applied) {
  const SourceLoc loc{origin, 0, 0};
  // every path of the document, for the messages that name the nearest ones (taken before
  // the value is set, and only when a message needs them)
  const auto all_paths = [&root]() { return collect_paths(root); };
  auto unknown_path = [&](const std::string& why) {
    diags.error(loc, o.path,
                why + "; nearest valid paths: " + list_paths(nearest(o.path, all_paths(), 3)));
    return false;
  };

  // the value, parsed as YAML within the same limits as a file (YAML::Load would ignore
  // what follows a first document: `1\n,`)
  Diagnostics parse;
  const std::optional<YAML::Node> parsed = parse_yaml_document(o.value, origin, parse);
  if (!parsed) {
    std::string why = parse.items().empty() ? std::string("unreadable") : parse.items().front().message;
    const std::string syntax = "YAML syntax error: ";
    if (why.compare(0, syntax.size(), syntax) == 0) why = why.substr(syntax.size());
    diags.error(loc, o.path, "cannot parse the value \"" + o.value + "\" as YAML: " + why);
    return false;
  }
  YAML::Node value = *parsed;
  if (!value.IsDefined() || value.IsNull()) {
    diags.error(loc, o.path, "expected a value after `=`");
    return false;
  }

  std::string malformed;
  const std::vector<std::string> segments = split_path(o.path, &malformed);
  if (!malformed.empty()) return unknown_path(malformed);
  for (const auto& s : segments)
    if (s.empty()) return unknown_path("malformed path (an empty element between dots)");

  // a key the file leaves out may be added when the scene format declares it
  // (SceneSpec::visit), or when it lies in a section the declaration leaves to the reader
  std::vector<std::string> pattern;  // of a declared field
  const Declared kind = declared_as(o.path, pattern);
  auto undeclared = [&] {
    const std::vector<std::string> known = declared_near(o.path);
    const std::string hint = did_you_mean(o.path, known);
    diags.error(loc, o.path,
                "unknown path: `" + o.path + "` is not an element of the scene format" +
                    (hint.empty() ? "; nearest valid paths: " + list_paths(nearest(o.path, known, 3)) : hint));
    return false;
  };

  // walk to the parent of the element set; list items by name, then by index
  YAML::Node parent = root;
  std::string canonical;
  std::string list_path;  // when `parent` is a list item: the list's path, and the item's index
  std::size_t item_index = 0;
  bool in_item = false;
  for (std::size_t k = 0; k < segments.size(); ++k) {
    const std::string& seg = segments[k];
    const bool last = k + 1 == segments.size();
    const YAML::Node& cparent = parent;
    if (cparent.IsMap()) {
      const YAML::Node child = cparent[seg];
      canonical = join_path(canonical, seg);
      if (!child.IsDefined() && kind == Declared::kUnknown) return undeclared();
      if (!child.IsDefined() && !last && kind == Declared::kField && pattern[k + 1] != FieldPaths::kItem) {
        // a declared field in a map the file leaves out: the map is made (not a list)
        parent[seg] = YAML::Node(YAML::NodeType::Map);
        parent.reset(parent[seg]);
        in_item = false;
        continue;
      }
      if (!child.IsDefined()) {
        if (!last) return unknown_path("unknown path: `" + canonical + "` does not exist");
        applied.added_key = kind != Declared::kField;
        applied.nearest_paths = nearest(o.path, all_paths(), 3);
        parent[seg] = value;
        break;
      }
      if (last) {
        parent[seg] = value;
        // a new name renames the item: its elements go by the new name
        if (in_item && (seg == "name" || seg == "feature"))
          canonical = join_path(join_path(list_path, item_key(parent, item_index)), seg);
        break;
      }
      in_item = false;
      parent.reset(child);
    } else if (cparent.IsSequence()) {
      std::size_t index = 0;
      if (!find_item(cparent, seg, index))
        return unknown_path("unknown path: `" + join_path(canonical, seg) + "` does not exist (list items are addressed by name or index)");
      if (last) {
        // the item is replaced: its elements go by the new item's name
        canonical = join_path(canonical, item_key(value, index));
        parent[index] = value;
        break;
      }
      list_path = canonical;
      item_index = index;
      in_item = true;
      canonical = join_path(canonical, item_key(cparent[index], index));
      parent.reset(cparent[index]);
    } else {
      return unknown_path("unknown path: `" + (canonical.empty() ? std::string("the document") : canonical) +
                          "` is a value, not a map or a list");
    }
  }
  applied.origin = origin;
  applied.path = canonical;
  applied.value = value;
  return true;
}

}  // namespace

bool from_override(const YAML::Node& node) {
  if (!node.IsDefined()) return false;
  const YAML::Mark m = node.Mark();
  return m.pos == 0 && m.line == 0 && m.column == 0;
}

std::vector<AppliedOverride> apply_overrides(YAML::Node& root, const std::vector<Override>& overrides,
                                             Diagnostics& diags) {
  std::vector<AppliedOverride> out;
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    AppliedOverride applied;
    const std::string origin = "<command line>:--set " + std::to_string(i + 1);
    if (apply_one(root, overrides[i], origin, diags, applied)) out.push_back(std::move(applied));
  }
  return out;
}

void attribute_to_overrides(Diagnostics& diags, const std::vector<AppliedOverride>& applied) {
  if (applied.empty()) return;
  Diagnostics out;
  for (Diagnostic d : diags.items()) {
    // the last override that set this element or one of its parents
    for (auto it = applied.rbegin(); it != applied.rend(); ++it) {
      if (!under(d.path, it->path)) continue;
      d.loc = SourceLoc{it->origin, 0, 0};
      if (it->added_key && d.path == it->path && d.message.rfind("unknown key", 0) == 0) {
        const std::size_t semi = d.message.find(';');
        d.message = d.message.substr(0, semi) + " (added by --set); nearest valid paths: " +
                    list_paths(it->nearest_paths);
      }
      break;
    }
    out.add(std::move(d));
  }
  diags = std::move(out);
}

}  // namespace scene
}  // namespace dexphase::control
