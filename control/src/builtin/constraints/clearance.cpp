// dexphase's geometric plugin types: the clearance between the hand's links and the
// workspace obstacles, from the Geometry attached to the data manager (geometry.hpp).
#include <cmath>
#include <limits>
#include <stdexcept>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"
#include "dexphase/control/model/geometry.hpp"

namespace dexphase::control::builtin {
namespace {

// min signed distance (m) of a set of links to one obstacle, or to every obstacle
class Clearance {
 public:
  Clearance(std::vector<int> links, std::string obstacle) : links_(std::move(links)), obstacle_(std::move(obstacle)) {}

  // realtime; names resolve when a geometry is first seen (string compares, no allocation)
  double value(const DataManager& dm) {
    const Geometry* g = dm.geometry();
    if (!g)
      throw std::logic_error("link_clearance: no geometry attached to the data manager (DataManager::set_geometry)");
    if (g != bound_) bind(*g);
    double d = std::numeric_limits<double>::infinity();
    for (int l : links_) d = std::min(d, index_ < 0 ? g->link_clearance(l) : g->distance(l, index_));
    return d;
  }

 private:
  void bind(const Geometry& g) {
    index_ = -1;
    if (!obstacle_.empty()) {
      index_ = g.obstacle_index(obstacle_);
      if (index_ < 0) throw std::invalid_argument("link_clearance: the scene has no obstacle `" + obstacle_ + "`");
    }
    bound_ = &g;
  }

  std::vector<int> links_;
  std::string obstacle_;
  const Geometry* bound_ = nullptr;
  int index_ = -1;
};

// params: exactly one of link, finger or fingers; obstacle (optional)
std::unique_ptr<Clearance> read_clearance(YamlReader& r, const HandModel& hand) {
  const bool by_link = r.has("link"), by_finger = r.has("finger"), by_fingers = r.has("fingers");
  if (int(by_link) + int(by_finger) + int(by_fingers) != 1) {
    r.error("", "give exactly one of `link` (a link name), `finger` (a finger name) or `fingers` (a list of finger names)");
    r.accept("link");
    r.accept("finger");
    r.accept("fingers");
    r.accept("obstacle");
    return nullptr;
  }
  std::vector<int> links;
  if (by_fingers) {
    const std::vector<std::string> names = r.strings("fingers");
    for (const std::string& name : names) {
      const int f = hand.finger_index(name);
      if (f < 0) {
        std::string known;
        for (const Finger& fi : hand.fingers()) known += (known.empty() ? "" : ", ") + fi.name;
        r.error("fingers", "unknown finger `" + name + "`; the hand's fingers are " + known);
        return nullptr;
      }
      for (int l : hand.fingers()[static_cast<std::size_t>(f)].links) links.push_back(l);
    }
    if (links.empty()) {
      r.error("fingers", "expected at least one finger name");
      return nullptr;
    }
  } else if (by_link) {
    const std::string name = r.required_string("link");
    const int l = hand.link_index(name);
    if (l < 0) {
      std::string names;
      for (const Link& k : hand.links()) names += (names.empty() ? "" : ", ") + k.name;
      r.error("link", "unknown link `" + name + "`; the hand's links are " + names);
      return nullptr;
    }
    links.push_back(l);
  } else {
    const int f = read_finger(r, "finger", hand);
    if (f < 0) return nullptr;
    links = hand.fingers()[static_cast<std::size_t>(f)].links;
  }
  const std::string obstacle = r.string("obstacle", "");
  return std::make_unique<Clearance>(std::move(links), obstacle);
}

class ClearanceFeature final : public Feature {
 public:
  explicit ClearanceFeature(std::unique_ptr<Clearance> c) : c_(std::move(c)) {}
  double update(const DataManager& dm) override { return c_->value(dm); }

 private:
  std::unique_ptr<Clearance> c_;
};

class ClearanceQuantity final : public ConstraintQuantity {
 public:
  explicit ClearanceQuantity(std::unique_ptr<Clearance> c) : c_(std::move(c)) {}
  double value(const DataManager& dm, const PhaseView&) override { return c_->value(dm); }

 private:
  std::unique_ptr<Clearance> c_;
};

constexpr const char* kClearanceDoc =
    "smallest signed distance (m) between a link, or any link of a finger or of several, and an obstacle or any "
    "obstacle of the controller's world model (the table is `table`); < 0 when penetrating, +inf beyond the "
    "geometry's range. params: link | finger | fingers, obstacle (optional)";

Manifest clearance_manifest() {
  Manifest m{{param::value("link", "a link", "", "none", "a link of the hand (or `finger`)"),
              param::value("finger", "finger", "", "none", "every link of a finger (or `link`)"),
              param::value("fingers", "list of fingers", "", "none", "every link of these fingers (or `link`)"),
              param::value("obstacle", "an obstacle", "", "any", "an obstacle of the scene, or `table`")},
             true};
  m.reads_geometry = true;
  return m;
}

}  // namespace

void register_geometry(Registry& r) {
  r.add_feature("link_clearance", {FeatureKind::kContext,
                                   [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<Feature> {
                                     auto c = read_clearance(rd, ctx.hand);
                                     if (!c) return nullptr;
                                     return std::make_unique<ClearanceFeature>(std::move(c));
                                   },
                                   kClearanceDoc, clearance_manifest()});
  r.add_constraint("link_clearance",
                   {false,
                    [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ConstraintQuantity> {
                      auto c = read_clearance(rd, ctx.hand);
                      if (!c) return nullptr;
                      return std::make_unique<ClearanceQuantity>(std::move(c));
                    },
                    std::string(kClearanceDoc) + "; e.g. soft: 0.010, hard: 0.002, below: true", clearance_manifest()});
}

}  // namespace dexphase::control::builtin
