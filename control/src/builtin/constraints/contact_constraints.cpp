// dexphase's contact and workspace constraint quantities: the fingertip's workspace box,
// the friction cone of its contact and the normal force of its contact (natural
// constraints of the paper's Figure 3: the contact defines limits on the normal and
// tangential interaction forces).
#include <algorithm>
#include <cmath>
#include <string>

#include "builtin/builtins.hpp"
#include "dexphase/control/core/data_manager.hpp"

namespace dexphase::control::builtin {
namespace {

// The contact normal a fingertip pushes along, in B: a fixed direction, or the one its
// Cartesian, force or object law published on the tick before (`law`).
class ContactNormal {
 public:
  ContactNormal(int finger, bool from_law, const Eigen::Vector3d& fixed)
      : finger_(finger), from_law_(from_law), fixed_(fixed) {}

  // realtime; false when no normal is known this tick
  bool get(const DataManager& dm, Eigen::Vector3d& n) const {
    if (!from_law_) {
      n = fixed_;
      return true;
    }
    const CommandContext& cc = dm.command_context();
    const auto f = static_cast<std::size_t>(finger_);
    if (f >= cc.tip_tick.size() || !CommandContext::fresh(cc.tip_tick[f], dm.tick_count())) return false;
    n = cc.force_normal_B.col(finger_);
    const double norm = n.norm();
    if (norm <= 0.0) return false;
    n /= norm;
    return true;
  }

  // normal and tangential parts of the force the tip exerts on what it touches (N)
  bool split(const DataManager& dm, double& normal, double& tangential) const {
    Eigen::Vector3d n;
    if (!get(dm, n)) return false;
    const Eigen::Vector3d push = -dm.tip_force_B(finger_);  // the sensor reports the force on the tip
    normal = n.dot(push);
    tangential = (push - normal * n).norm();
    return true;
  }

 private:
  int finger_;
  bool from_law_;
  Eigen::Vector3d fixed_;
};

// params: finger, normal (`law` or [x, y, z] in B; default law)
std::unique_ptr<ContactNormal> read_normal(YamlReader& r, const BuildContext& ctx) {
  const int finger = read_finger(r, "finger", ctx.hand);
  bool from_law = true;
  Eigen::Vector3d fixed = Eigen::Vector3d::Zero();
  const YAML::Node node = r.child("normal");
  if (node.IsDefined() && node.IsScalar()) {
    if (node.Scalar() != "law") r.error("normal", "expected `law` or a direction [x, y, z] in B");
  } else if (node.IsDefined()) {
    fixed = r.vec3("normal", Eigen::Vector3d::Zero());
    if (fixed.norm() <= 0.0) {
      r.error("normal", "the direction must not be zero");
      return nullptr;
    }
    fixed.normalize();
    from_law = false;
  }
  if (finger < 0) return nullptr;
  return std::make_unique<ContactNormal>(finger, from_law, fixed);
}

// |f_t| / f_n: past the friction coefficient the contact slips. 0 without contact (force
// below `min_force_n`, or no normal known); f_n is floored at `min_force_n`, so a contact
// that pulls or is loaded sideways only reads a large ratio, never a division by zero.
class FrictionCone final : public ConstraintQuantity {
 public:
  FrictionCone(std::unique_ptr<ContactNormal> n, double min_force_n) : n_(std::move(n)), min_(min_force_n) {}
  double value(const DataManager& dm, const PhaseView&) override {
    double fn = 0.0, ft = 0.0;
    if (!n_->split(dm, fn, ft) || std::hypot(fn, ft) < min_) return 0.0;
    return ft / std::max(fn, min_);
  }

 private:
  std::unique_ptr<ContactNormal> n_;
  double min_;
};

// f_n (N), the force the tip pushes with along the contact normal; 0 when no normal is known.
class NormalForce final : public ConstraintQuantity {
 public:
  explicit NormalForce(std::unique_ptr<ContactNormal> n) : n_(std::move(n)) {}
  double value(const DataManager& dm, const PhaseView&) override {
    double fn = 0.0, ft = 0.0;
    return n_->split(dm, fn, ft) ? fn : 0.0;
  }

 private:
  std::unique_ptr<ContactNormal> n_;
};

// How far the fingertip point is outside the box [min, max] (m, in B): the Euclidean
// distance to the box when outside, minus the distance to the nearest face when inside.
class Workspace final : public ConstraintQuantity {
 public:
  Workspace(int finger, const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) : finger_(finger), lo_(lo), hi_(hi) {}
  double value(const DataManager& dm, const PhaseView&) override {
    const Eigen::Vector3d& p = dm.tip_position_B(finger_);
    const Eigen::Vector3d below = (lo_ - p).cwiseMax(0.0), above = (p - hi_).cwiseMax(0.0);
    const double outside = (below + above).norm();
    if (outside > 0.0) return outside;
    return -std::min((p - lo_).minCoeff(), (hi_ - p).minCoeff());
  }

 private:
  int finger_;
  Eigen::Vector3d lo_, hi_;
};

}  // namespace

void register_contact_constraints(Registry& r) {
  r.add_constraint("friction_cone",
                   {true,
                    [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ConstraintQuantity> {
                      auto n = read_normal(rd, ctx);
                      const double min_force = rd.number("min_force_n", 0.05, Range::positive_only());
                      if (!n) return nullptr;
                      return std::make_unique<FrictionCone>(std::move(n), min_force);
                    },
                    "tangential over normal force of a fingertip's contact (|f_t| / f_n), against the friction "
                    "coefficient: e.g. soft: 0.6, hard: 0.8 for mu = 0.8; 0 without contact. params: finger, "
                    "normal (`law`: the law's push direction, default; or [x, y, z] in B), min_force_n (N, "
                    "default 0.05)",
                    Manifest{{param::finger(), param::value("normal", "law or [x, y, z]", "", "law", "the contact normal: the law's push direction, or fixed in B"),
                              param::number("min_force_n", "N", Range::positive_only(), "0.05",
                                            "below it there is no contact (the ratio is 0)")},
                             true}});
  r.add_constraint("contact_normal_force",
                   {true,
                    [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ConstraintQuantity> {
                      auto n = read_normal(rd, ctx);
                      if (!n) return nullptr;
                      return std::make_unique<NormalForce>(std::move(n));
                    },
                    "the normal force a fingertip pushes with (N); a range is two constraints, the lower bound "
                    "with below: true. params: finger, normal (`law`, default, or [x, y, z] in B)",
                    Manifest{{param::finger(), param::value("normal", "law or [x, y, z]", "", "law", "the contact normal: the law's push direction, or fixed in B")}, true}});
  r.add_constraint("workspace",
                   {false,
                    [](YamlReader& rd, const BuildContext& ctx) -> std::unique_ptr<ConstraintQuantity> {
                      const int finger = read_finger(rd, "finger", ctx.hand);
                      const std::vector<double> lo = rd.numbers("min", 3), hi = rd.numbers("max", 3);
                      // required; checked here so that the error sits at the key's path
                      if (!rd.has("min")) rd.error("min", "required: the box's lower corner [x, y, z] in B (m)");
                      if (!rd.has("max")) rd.error("max", "required: the box's upper corner [x, y, z] in B (m)");
                      if (finger < 0 || lo.size() != 3 || hi.size() != 3) return nullptr;
                      for (int a = 0; a < 3; ++a)
                        if (lo[static_cast<std::size_t>(a)] > hi[static_cast<std::size_t>(a)]) {
                          rd.error("max", "every coordinate of `max` must be >= that of `min`");
                          return nullptr;
                        }
                      return std::make_unique<Workspace>(finger, Eigen::Vector3d(lo[0], lo[1], lo[2]),
                                                         Eigen::Vector3d(hi[0], hi[1], hi[2]));
                    },
                    "how far a fingertip is outside a box in B (m; negative inside: minus the distance to the "
                    "nearest face); e.g. soft: 0, hard: 0.005. params: finger, min [x, y, z], max [x, y, z]",
                    Manifest{{param::finger(),
                              param::value("min", "[x, y, z]", "m", "required", "the box's lower corner in B"),
                              param::value("max", "[x, y, z]", "m", "required", "the box's upper corner in B, >= min")},
                             true}});
}

}  // namespace dexphase::control::builtin
