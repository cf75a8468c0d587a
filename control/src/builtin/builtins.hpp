// Internal: registration of dexphase's own plugin types, and helpers their factories share.
#pragma once

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "dexphase/control/core/registry.hpp"

namespace dexphase::control::builtin {

// Every built-in type, from the one list (register.cpp, which also declares each file's
// registration function).
void register_all(Registry& r);

// Read `key` as a finger name of the hand; an error lists the hand's fingers. -1 on error.
int read_finger(YamlReader& r, const std::string& key, const HandModel& hand);
// Read `key` as a moving joint name of the hand; returns its q index, -1 on error.
int read_dof(YamlReader& r, const std::string& key, const HandModel& hand);

// A feature of one finger: the manifest's `finger` (read first, checked against the
// hand), then the type's own `params`; `make(reader, finger)` builds it.
template <class Make>
Registry::FeatureType finger_feature(FeatureKind kind, std::string doc, Make make, std::vector<ParamDecl> params = {}) {
  Manifest m;
  m.per_finger = true;
  m.params.push_back(param::finger());
  for (ParamDecl& p : params) m.params.push_back(std::move(p));
  return {kind,
          [make](YamlReader& r, const BuildContext& ctx) -> std::unique_ptr<Feature> {
            const int f = read_finger(r, "finger", ctx.hand);
            if (f < 0) return nullptr;
            return make(r, f);
          },
          std::move(doc), std::move(m)};
}

}  // namespace dexphase::control::builtin
