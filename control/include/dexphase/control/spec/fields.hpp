// A spec struct declares its YAML keys once, in a member template
//
//   template <class A> void visit(A& a) {
//     a("rate_hz", physics_rate_hz, "Hz", rate_range());       // a field: key, member, unit, range
//     a.group("encoder", [&](auto& g) { g("noise", encoder_noise_rad, "rad", Range::at_least(0.0)); });
//     a.nested("base", base);                                   // a member that declares its own keys
//     a.section("fingers");                                     // a key read by the loader's own code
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

  void section(const std::string& key);

 private:
  using Handlers = std::map<std::string, std::function<void(YamlReader&)>>;
  FieldReader(YamlReader& reader, const Handlers& sections) : r_(reader), sections_(sections) {}
  // runs the handler of `key` when there is one
  bool handled(const std::string& key);

  YamlReader& r_;
  Handlers sections_;
};

// Every element path a declaration names, under `prefix`: its fields (`fields`) and its
// sections (`sections`, whose contents the declaration does not describe).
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
  void section(const std::string& key) { sections.push_back(join(key)); }

 private:
  std::string join(const std::string& key) const { return prefix_.empty() ? key : prefix_ + "." + key; }
  std::string prefix_;
};

}  // namespace dexphase::control
