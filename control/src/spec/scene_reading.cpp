#include "spec/scene_reading.hpp"

#include <algorithm>
#include <map>
#include <set>
#include <string_view>

namespace dexphase::control::scene {

std::string shown(const YAML::Node& n) {
  if (!n.IsDefined() || n.IsNull()) return "nothing";
  if (n.IsScalar()) return "\"" + n.Scalar() + "\"";
  if (n.IsSequence()) return "a list";
  if (n.IsMap()) return "a map";
  return "an undefined value";
}

std::string item_key(const YAML::Node& item, std::size_t index) {
  if (item.IsMap()) {
    for (const char* key : {"name", "feature"}) {
      const YAML::Node& citem = item;
      const YAML::Node k = citem[key];
      if (k.IsDefined() && k.IsScalar() && !k.Scalar().empty()) return k.Scalar();
    }
  }
  return std::to_string(index);
}

std::string join_path(const std::string& parent, const std::string& segment) {
  return parent.empty() ? segment : parent + "." + segment;
}


namespace {

// aliases can make a short document expand without bound: walks stop at this many elements
constexpr std::size_t kMaxElements = 100000;

void collect(const YAML::Node& node, const std::string& path, std::vector<std::string>& out) {
  if (out.size() > kMaxElements) return;
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar()) continue;
      const std::string p = join_path(path, it->first.Scalar());
      out.push_back(p);
      collect(it->second, p, out);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      const YAML::Node item = node[i];
      const std::string p = join_path(path, item_key(item, i));
      out.push_back(p);
      collect(item, p, out);
    }
  }
}

}  // namespace

std::vector<std::string> collect_paths(const YAML::Node& root) {
  std::vector<std::string> out;
  collect(root, "", out);
  return out;
}

void for_each_item(YamlReader& r, const std::string& key,
                   const std::function<void(const YAML::Node&, const std::string&)>& f) {
  const YAML::Node list = r.child(key);
  if (!list.IsDefined()) return;
  if (!list.IsSequence()) {
    r.error(key, "expected a list, got " + shown(list));
    return;
  }
  for (std::size_t i = 0; i < list.size(); ++i) {
    const YAML::Node item = list[i];
    f(item, join_path(r.child_path(key), item_key(item, i)));
  }
}

void for_each_pair(YamlReader& r, const std::string& key,
                   const std::function<void(const YAML::Node&, const YAML::Node&, const std::string&)>& f) {
  const YAML::Node map = r.child(key);
  if (!map.IsDefined()) return;
  if (!map.IsMap()) {
    r.error(key, "expected a map, got " + shown(map));
    return;
  }
  for (auto it = map.begin(); it != map.end(); ++it) {
    if (!it->first.IsScalar() || it->first.Scalar().empty()) {
      r.diags().error(loc_of(it->first, r.file()), r.child_path(key), "expected a name as key, got " + shown(it->first));
      continue;
    }
    f(it->first, it->second, join_path(r.child_path(key), it->first.Scalar()));
  }
}

PluginSpec read_plugin_node(const YAML::Node& node, const std::string& path, const std::string& file,
                            Diagnostics& diags) {
  PluginSpec spec;
  spec.loc = loc_of(node, file);
  spec.path = path;
  if (!node.IsMap()) {
    diags.error(spec.loc, path, "expected a map with a `type`, got " + shown(node));
    return spec;
  }
  const YAML::Node type = node["type"];
  if (!type.IsDefined() || type.IsNull()) {
    diags.error(spec.loc, path, "missing required key `type`");
    return spec;
  }
  if (!type.IsScalar() || type.Scalar().empty()) {
    diags.error(loc_of(type, file), join_path(path, "type"), "expected a type name, got " + shown(type));
    return spec;
  }
  spec.type = type.Scalar();
  spec.params = node;
  return spec;
}

PluginSpec read_plugin(YamlReader& r, const std::string& key) {
  const YAML::Node node = r.child(key);
  if (!node.IsDefined()) return {};
  return read_plugin_node(node, r.child_path(key), r.file(), r.diags());
}

bool require(YamlReader& r, const std::string& key, const std::string& what) {
  if (!r.valid() || r.has(key)) return true;
  r.accept(key);
  r.error("", "missing required key `" + key + "`" + (what.empty() ? "" : " (" + what + ")"));
  return false;
}

bool NameSet::add(const std::string& name, const SourceLoc& loc, const std::string& path, Diagnostics& diags) {
  auto [it, inserted] = seen_.emplace(name, loc);
  if (inserted) return true;
  const SourceLoc& first = it->second;
  std::string where;
  if (first.line > 0) where = " (first declared at line " + std::to_string(first.line) + ")";
  diags.error(loc, path, "duplicate " + what_ + " `" + name + "`" + where);
  return false;
}

std::vector<std::string> NameSet::names() const {
  std::vector<std::string> out;
  for (const auto& kv : seen_) out.push_back(kv.first);
  return out;
}

namespace {

// Where the walk is, for a message: built only when there is one to give (a path string
// per node was most of a scene's load once the parse itself is saved).
struct WalkPath {
  const WalkPath* parent = nullptr;
  const std::string* key = nullptr;      // a map's key, or
  const YAML::Node* item = nullptr;      // a sequence's item, at
  std::size_t index = 0;
  std::string str() const {
    std::string segment = key ? *key : item_key(*item, index);
    return parent && parent->parent ? join_path(parent->str(), segment) : parent ? segment : std::string();
  }
};

int line_of(const YAML::Node& node) {
  const YAML::Mark m = node.Mark();
  return m.line >= 0 ? m.line + 1 : 0;
}

// false once the walk has seen more than kMaxElements elements
bool duplicate_keys(const YAML::Node& node, const WalkPath& path, const std::string& file, Diagnostics& diags,
                    int depth, std::size_t& seen_elements) {
  if (depth > 256) return true;  // yaml-cpp refuses deeper documents anyway
  if (++seen_elements > kMaxElements) return false;
  if (node.IsMap()) {
    // key -> the line it was first given at (a map may hold 100000 keys); the keys are the
    // document's own strings
    std::map<std::string_view, int> seen;
    for (auto it = node.begin(); it != node.end(); ++it) {
      if (!it->first.IsScalar()) continue;
      const std::string& key = it->first.Scalar();
      const WalkPath here{&path, &key, nullptr, 0};
      const auto [first, fresh] = seen.emplace(key, line_of(it->first));
      if (!fresh) {
        diags.error(loc_of(it->first, file), here.str(),
                    "duplicate key `" + key + "` (first given at line " + std::to_string(first->second) + ")");
        continue;
      }
      if (!duplicate_keys(it->second, here, file, diags, depth + 1, seen_elements)) return false;
    }
  } else if (node.IsSequence()) {
    std::size_t i = 0;
    for (auto it = node.begin(); it != node.end(); ++it, ++i) {
      const YAML::Node item = *it;
      if (!duplicate_keys(item, WalkPath{&path, nullptr, &item, i}, file, diags, depth + 1, seen_elements))
        return false;
    }
  }
  return true;
}

}  // namespace

void check_override_duplicate_keys(const std::vector<AppliedOverride>& applied, const std::string& file,
                                   Diagnostics& diags) {
  const WalkPath top{};
  for (const AppliedOverride& a : applied) {
    if (!a.value.IsMap() && !a.value.IsSequence()) continue;
    std::size_t seen = 0;
    duplicate_keys(a.value, WalkPath{&top, &a.path, nullptr, 0}, file, diags, 0, seen);
  }
}

void check_duplicate_keys(const YAML::Node& root, const std::string& file, Diagnostics& diags) {
  std::size_t seen = 0;
  if (!duplicate_keys(root, WalkPath{}, file, diags, 0, seen))
    diags.error(loc_of(root, file), "",
                "the document has more than " + std::to_string(kMaxElements) +
                    " elements (aliases that expand without bound?)");
}

}  // namespace dexphase::control::scene
