// A spec struct declares its YAML keys once, in a member template
//
//   template <class A> void visit(A& a) {
//     a("rate_hz", rate_hz, "Hz", rate_range());               // a field: key, member, unit, range
//     a.group("encoder", [&](auto& g) { g("noise", encoder_noise, "rad", Range::at_least(0.0)); });
//     a.nested("base", base);                                   // a member that declares its own keys
//     a.section("fingers");                                     // a key read by the loader's own code
//     a.required("t", t, "s", time_range());                    // a field the map must hold
//     a.optional("contact", contact);                           // a std::optional nested struct
//     a.list("objects", objects);                               // a list of maps, each declaring its keys
//   }
//
// and every user of the keys walks that declaration with an archive: FieldReader reads a
// YAML map into the fields (the struct's initialisers are the defaults; unknown keys are
// errors with a "did you mean"), FieldPaths lists the element paths a `--set` may name, and
// the tests set and read back every declared path. The order of the declaration is the
// order values are read in, and so the order of their diagnostics.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::control {

// Reads the keys a struct declares from `reader`'s map. Keys declared as sections are read
// by the handler registered for them (`on_section`), when the declaration reaches them.
class FieldReader {
 public:
  explicit FieldReader(YamlReader& reader) : r_(reader) {}

  YamlReader& reader() { return r_; }

  // The code that reads section `key` (called with the reader of the map that holds it),
  // or a group or nested struct in its place; a section without a handler is accepted as
  // read, whatever it holds.
  FieldReader& on_section(const std::string& key, std::function<void(YamlReader&)> handler) {
    sections_[r_.child_path(key)] = std::move(handler);
    return *this;
  }

  void operator()(const std::string& key, double& field, const char* unit, Range range = {});
  void operator()(const std::string& key, int& field, const char* unit, Range range = {});
  void operator()(const std::string& key, bool& field, const char* unit);
  void operator()(const std::string& key, std::string& field, const char* unit);
  // each component within `range` (its max bounds the magnitude when only max is given)
  void operator()(const std::string& key, Eigen::Vector3d& field, const char* unit, Range range = {});
  void operator()(const std::string& key, std::uint64_t& field, const char* unit);

  // A field the map must hold (an error names it when it is absent).
  void required(const std::string& key, double& field, const char* unit, Range range = {});
  void required(const std::string& key, std::string& field, const char* unit);
  void required(const std::string& key, Eigen::Vector3d& field, const char* unit, Range range = {});

  // A declared key this map may not hold (e.g. for its type): it is left unread, so that
  // the map's finish() reports it as unknown. Called by a handler of an earlier key.
  void leave(const std::string& key) { left_.insert(key); }

  // A group or a nested struct whose key has a section handler is read by the handler.
  template <class F>
  void group(const std::string& key, F&& declare) {
    if (handled(key)) return;
    YamlReader sub(r_.child(key), r_.child_path(key), r_.file(), r_.diags());
    FieldReader g(sub, sections_);
    declare(g);
    sub.finish();
  }

  template <class T>
  void nested(const std::string& key, T& member) {
    group(key, [&](FieldReader& g) { member.visit(g); });
  }

  // Present when the map holds the key (then read as nested), else left empty.
  template <class T>
  void optional(const std::string& key, std::optional<T>& member) {
    if (handled(key)) return;
    if (!r_.has(key)) {
      r_.accept(key);
      member.reset();
      return;
    }
    member.emplace();
    nested(key, *member);
  }

  // A list of maps: its items (names, checks across items) are the loader's to read, so
  // the key needs a section handler; without one it is accepted as read.
  template <class T>
  void list(const std::string& key, std::vector<T>&) {
    section(key);
  }

  void section(const std::string& key);

 private:
  using Handlers = std::map<std::string, std::function<void(YamlReader&)>>;
  FieldReader(YamlReader& reader, const Handlers& sections) : r_(reader), sections_(sections) {}
  // runs the handler of `key` when there is one (true, running none, for a key left unread)
  bool handled(const std::string& key);
  bool left(const std::string& key) const { return left_.count(key) > 0; }

  YamlReader& r_;
  Handlers sections_;
  std::set<std::string> left_;
};

// Every element path a declaration names, under `prefix`: its fields (`fields`) and its
// sections (`sections`, whose contents the declaration does not describe). The items of a
// declared list stand as `*`: `objects.*.mass`.
class FieldPaths {
 public:
  explicit FieldPaths(std::string prefix = {}) : prefix_(std::move(prefix)) {}

  std::vector<std::string> fields;
  std::vector<std::string> sections;

  template <class T, class... Rest>
  void operator()(const std::string& key, T&, const char*, Rest&&...) {
    fields.push_back(join(key));
  }
  template <class F>
  void group(const std::string& key, F&& declare) {
    FieldPaths g(join(key));
    declare(g);
    fields.insert(fields.end(), g.fields.begin(), g.fields.end());
    sections.insert(sections.end(), g.sections.begin(), g.sections.end());
  }
  template <class T>
  void nested(const std::string& key, T& member) {
    group(key, [&](FieldPaths& g) { member.visit(g); });
  }
  template <class T, class... Rest>
  void required(const std::string& key, T&, const char*, Rest&&...) {
    fields.push_back(join(key));
  }
  template <class T>
  void optional(const std::string& key, std::optional<T>&) {
    T member;
    nested(key, member);
  }
  // the items of a list are named `*` (by name or index in a `--set` path)
  template <class T>
  void list(const std::string& key, std::vector<T>&) {
    T item;
    nested(key + "." + kItem, item);
  }
  void section(const std::string& key) { sections.push_back(join(key)); }

  // the path segment that stands for any item of a declared list
  static constexpr const char* kItem = "*";

 private:
  std::string join(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::string prefix_;
};

}  // namespace dexphase::control
