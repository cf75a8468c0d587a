// Scene files: YAML -> SceneSpec. The order of work: parse, apply `--set` overrides to the
// tree, look for keys given twice, read every section (types, ranges, unknown keys), load
// the hand, check names against it, then check the task's structure (check_task). Every
// problem becomes a diagnostic; nothing here throws for bad input.
#include "dexphase/control/spec/scene_loader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <sstream>

#include "dexphase/control/model/geometry.hpp"
#include "dexphase/control/model/geometry_check.hpp"
#include "dexphase/control/model/world_triggers.hpp"
#include "dexphase/control/core/registry.hpp"
#include "dexphase/control/spec/task_check.hpp"
#include "dexphase/control/spec/text_file.hpp"
#include "spec/scene_reading.hpp"

namespace dexphase::control {

namespace fs = std::filesystem;
using scene::for_each_item;
using scene::for_each_pair;
using scene::NameSet;
using scene::require;

namespace {

// the longest side of a shape (m): the worlds and the geometry work at hand scale
constexpr double kMaxSizeM = 100.0;
const Range kSize = Range::positive_at_most(kMaxSizeM);

// where an element was read, for checks made after reading
struct Where {
  SourceLoc loc;
  std::string path;
};

// what reading learnt for the checks that follow it
struct ReadNotes {
  SourceLoc urdf;                // the `hand.urdf` value
  std::vector<Where> initial_q;  // one per entry of `hand.initial_q`, in order
  bool has_task = false;         // the task section is a map (else its checks would only repeat that)
};

class SceneReader {
 public:
  SceneReader(std::string file, std::string base_dir, Diagnostics& d)
      : file_(std::move(file)), base_dir_(std::move(base_dir)), d_(d) {}

  const ReadNotes& notes() const { return notes_; }

  // every section of `root` into `s`, in the order SceneSpec::visit declares them
  void read(const YAML::Node& root, SceneSpec& s) {
    YamlReader r(root, "", file_, d_);
    if (!r.valid()) return;
    FieldReader fields(r);
    fields.on_section("name", [&](YamlReader& x) {
      if (x.has("name")) s.name = x.required_name("name");
      else x.accept("name");
      if (s.name.empty()) x.error("name", "expected a scene name");
    });
    fields.on_section("hand", [&](YamlReader& x) {
      if (require(x, "hand", "the hand: {urdf: FILE, ...}")) read_hand(x.child("hand"), s.hand);
    });
    fields.on_section("objects", [&](YamlReader& x) { read_objects(x, s.objects); });
    fields.on_section("table", [&](YamlReader& x) {
      if (x.has("table")) {
        s.table.present = true;
        read_table(x.child("table"), s.table);
      } else {
        x.accept("table");
      }
    });
    fields.on_section("obstacles", [&](YamlReader& x) {
      read_obstacles(x, s.obstacles);
      // the geometry names the table `table`: an obstacle of that name would shadow it
      for (const ObstacleSpec& o : s.obstacles)
        if (s.table.present && o.name == Geometry::kTableName)
          d_.error(o.loc, o.path + ".name",
                   std::string("the obstacle name `") + Geometry::kTableName +
                       "` is taken by the scene's table; choose another name");
    });
    fields.on_section("sensors", [&](YamlReader& x) { read_sensors(x.child("sensors"), s.sensors); });
    fields.on_section("disturbances", [&](YamlReader& x) { read_disturbances(x, s); });
    fields.on_section("physics", [&](YamlReader& x) { read_physics(x.child("physics"), s.physics); });
    fields.on_section("metrics.transition", [&](YamlReader& x) { read_transition(x, s); });
    fields.on_section("dds", [&](YamlReader& x) {
      if (x.has("dds")) read_dds(x.child("dds"), s.dds);
      else x.accept("dds");
    });
    fields.on_section("task", [&](YamlReader& x) {
      if (!require(x, "task", "phases, events and features")) return;
      const YAML::Node task = x.child("task");
      s.task = scene::read_task(task, "task", file_, d_);
      const YAML::Node& ctask = task;
      if (ctask.IsMap()) {
        notes_.has_task = true;
        control_rate_loc_ = ctask["control_rate_hz"].IsDefined() ? loc_of(ctask["control_rate_hz"], file_)
                                                                   : loc_of(task, file_);
      }
    });
    s.visit(fields);
    r.finish();
    check_rates(s);
    check_metrics(s);
    check_triggers(s);
  }

 private:
  // --- small parts ---

  // every item of the list at `key`, read through its declaration: `prepare(fields, item)`
  // adds the item's own section handlers; `after(reader, item)` checks what was read and
  // says whether the item's keys are complete enough to report unknown ones. Items with
  // a name seen before, or without one, are reported and left out.
  template <class T, class Prepare, class After>
  void read_named_items(YamlReader& r, const std::string& key, const char* what, std::vector<T>& out,
                        Prepare&& prepare, After&& after) {
    NameSet names(what);
    for_each_item(r, key, [&](const YAML::Node& node, const std::string& path) {
      T item;
      item.loc = loc_of(node, file_);
      item.path = path;
      YamlReader x(node, path, file_, d_);
      if (!x.valid()) return;
      FieldReader fields(x);
      fields.on_section("name", [&](YamlReader& y) { item.name = y.required_name("name"); });
      prepare(fields, item);
      item.visit(fields);
      if (after(x, item)) x.finish();
      if (item.name.empty()) return;
      if (names.add(item.name, item.loc, path, d_)) out.push_back(std::move(item));
    });
  }

  // the `shape` of an object or obstacle
  void on_shape(FieldReader& fields, ShapeSpec& shape) {
    fields.on_section("shape", [this, out = &shape](YamlReader& x) {
      if (require(x, "shape", "{type: box, size: [x, y, z]} or a sphere, cylinder or capsule"))
        *out = read_shape(x.child("shape"), x.child_path("shape"));
    });
  }

  // an error at `key` of `r` when the scene has no object `name`
  void check_object(YamlReader& r, const std::string& key, const SceneSpec& s, const std::string& name) {
    if (object_exists(s, name)) return;
    std::vector<std::string> known;
    for (const auto& o : s.objects) known.push_back(o.name);
    std::string msg = "unknown object `" + name + "`";
    msg += known.empty() ? std::string("; the scene has no objects") : did_you_mean(name, known);
    r.error(key, msg);
  }

  // `n` sizes, each in (0, kMaxSizeM]
  std::vector<double> positive_numbers(YamlReader& r, const std::string& key, std::size_t n) {
    auto v = r.numbers(key, n);
    for (double x : v) {
      if (x > 0.0 && x <= kMaxSizeM) continue;
      std::ostringstream os;
      os << "expected " << n << " numbers > 0";
      if (x > 0.0) os << " and <= " << kMaxSizeM << " m";
      os << ", got " << x;
      r.error(key, os.str());
      return {};
    }
    return v;
  }

  // a shape; with `pose`, also its `pose` (a link's collision shape in hand.collision)
  ShapeSpec read_shape(const YAML::Node& node, const std::string& path, PoseSpec* pose = nullptr) {
    ShapeSpec s;
    YamlReader r(node, path, file_, d_);
    if (!r.valid()) return s;
    if (pose != nullptr) {
      FieldReader fields(r);
      fields.nested("pose", *pose);
    }
    require(r, "type", "box, sphere, cylinder or capsule");
    const std::string type = r.choice("type", {"box", "sphere", "cylinder", "capsule"}, "");
    if (type == "box") {
      s.type = Shape::Type::kBox;
      if (require(r, "size", "3 side lengths in m")) {
        auto v = positive_numbers(r, "size", 3);
        if (v.size() == 3) s.size_m = {v[0], v[1], v[2]};
      }
    } else if (type == "sphere") {
      s.type = Shape::Type::kSphere;
      s.size_m = {r.required_number("radius", kSize), 0.0, 0.0};
    } else if (type == "cylinder" || type == "capsule") {
      s.type = type == "cylinder" ? Shape::Type::kCylinder : Shape::Type::kCapsule;
      const double radius = r.required_number("radius", kSize);
      const double length = r.required_number("length", kSize);
      s.size_m = {radius, length, 0.0};
    }
    if (!type.empty()) r.finish();
    return s;
  }

  // --- sections ---

  void read_hand(const YAML::Node& node, HandSpec& h) {
    YamlReader r(node, "hand", file_, d_);
    h.loc = r.loc();
    if (!r.valid()) return;
    FieldReader fields(r);
    fields.on_section("urdf", [&](YamlReader& x) {
      const std::string urdf = x.required_string("urdf");
      notes_.urdf = x.loc("urdf");
      if (!urdf.empty()) h.urdf = resolve(urdf);
    });
    fields.on_section("fingers", [&](YamlReader& x) {
      NameSet names("finger name");
      for_each_item(x, "fingers", [&](const YAML::Node& item, const std::string& path) {
        YamlReader f(item, path, file_, d_);
        if (!f.valid()) return;
        FingerHint hint;
        hint.name = f.required_name("name");
        hint.tip_link = f.required_string("tip_link");
        hint.loc = f.loc();
        if (f.has("tip_point")) hint.tip_point_L = f.vec3("tip_point", Eigen::Vector3d::Zero());
        if (f.has("pad_normal")) {
          const Eigen::Vector3d n = f.vec3("pad_normal", Eigen::Vector3d::Zero());
          if (n.norm() > 1e-9) hint.pad_normal_L = n;
          else f.error("pad_normal", "expected the pad's outward normal [x, y, z] in the tip link frame, not zero");
        }
        if (f.has("links")) hint.links = f.strings("links");
        for (const char* key : {"tip_point", "pad_normal", "links"}) f.accept(key);  // optional: known when absent
        f.finish();
        if (hint.name.empty() || hint.tip_link.empty()) return;
        if (names.add(hint.name, f.loc(), path, d_)) h.fingers.push_back(hint);
      });
    });
    fields.on_section("initial_q", [&](YamlReader& x) {
      for_each_pair(x, "initial_q", [&](const YAML::Node& k, const YAML::Node& v, const std::string& path) {
        double q = 0.0;
        if (read_number(v, q) != NumberRead::kOk) {
          d_.error(loc_of(v, file_), path, number_error(v, "a joint position (rad or m)"));
          return;
        }
        h.initial_q.emplace_back(k.Scalar(), q);
        notes_.initial_q.push_back({loc_of(k, file_), path});
      });
    });
    fields.on_section("package_path", [&](YamlReader& x) {
      if (!x.has("package_path")) return x.accept("package_path");
      const YAML::Node list = x.node()["package_path"];
      if (!list.IsSequence() && !list.IsScalar()) {
        x.child("package_path");
        x.error("package_path", "expected a list of folders, got " + scene::shown(list));
        return;
      }
      for (const std::string& folder : x.strings("package_path")) h.package_path.push_back(resolve(folder));
    });
    fields.on_section("collision", [&](YamlReader& x) {
      for_each_pair(x, "collision", [&](const YAML::Node& k, const YAML::Node& v, const std::string& path) {
        const std::string link = k.Scalar();
        h.collision_locs[link] = loc_of(k, file_);
        std::vector<Shape>& shapes = h.collision[link];
        if (!v.IsSequence()) {
          d_.error(loc_of(v, file_), path,
                   "expected a list of shapes ({type: box, size: [x, y, z], pose: {position, rpy}}, or a sphere, "
                   "cylinder or capsule), got " + scene::shown(v));
          return;
        }
        for (std::size_t i = 0; i < v.size(); ++i) {
          PoseSpec pose;
          const ShapeSpec shape = read_shape(v[i], scene::join_path(path, std::to_string(i)), &pose);
          Shape out;
          out.type = shape.type;
          out.size = shape.size_m;
          out.X_LS = pose.isometry();
          shapes.push_back(out);
        }
      });
    });
    fields.on_section("joint_limits", [&](YamlReader& x) {
      for_each_pair(x, "joint_limits", [&](const YAML::Node& k, const YAML::Node& v, const std::string& path) {
        double lim[2] = {0.0, 0.0};
        bool ok = v.IsSequence() && v.size() == 2;
        for (std::size_t i = 0; ok && i < 2; ++i) ok = read_number(v[i], lim[i]) == NumberRead::kOk;
        if (!ok) {
          d_.error(loc_of(v, file_), path,
                   "expected the joint's range [lower, upper] (two finite numbers, rad or m), got " + scene::shown(v));
          return;
        }
        if (!(lim[0] < lim[1])) {
          std::ostringstream os;
          os << "lower limit " << lim[0] << " is not below upper limit " << lim[1];
          d_.error(loc_of(v, file_), path, os.str());
          return;
        }
        h.joint_limits[k.Scalar()] = {lim[0], lim[1]};
        h.joint_limit_locs[k.Scalar()] = loc_of(k, file_);
      });
    });
    fields.on_section("mesh.decomposition", [&](YamlReader& x) {
      h.mesh_per_part = x.choice("decomposition", {"hull", "per_part"}, "hull") == "per_part";
    });
    h.visit(fields);
    r.finish();
  }

  void read_objects(YamlReader& r, std::vector<ObjectSpec>& out) {
    read_named_items(
        r, "objects", "object name", out, [&](FieldReader& fields, ObjectSpec& o) { on_shape(fields, o.shape); },
        [](YamlReader&, ObjectSpec&) { return true; });
  }

  void read_table(const YAML::Node& node, TableSpec& t) {
    YamlReader r(node, "table", file_, d_);
    FieldReader fields(r);
    fields.on_section("size", [&](YamlReader& x) {
      if (!x.has("size")) return x.accept("size");
      auto v = positive_numbers(x, "size", 3);
      if (v.size() == 3) t.size = {v[0], v[1], v[2]};
    });
    fields.on_section("center", [&](YamlReader& x) {
      if (!x.has("center")) return x.accept("center");
      auto v = x.numbers("center", 2);
      if (v.size() == 2 && std::max(std::abs(v[0]), std::abs(v[1])) > kMaxPositionM) {
        std::ostringstream os;
        os << "expected 2 numbers in [" << -kMaxPositionM << ", " << kMaxPositionM << "] (m), got [" << v[0] << ", "
           << v[1] << "]";
        x.error("center", os.str());
      } else if (v.size() == 2) {
        t.center = {v[0], v[1]};
      }
    });
    on_model(fields, t.model);
    t.visit(fields);
    r.finish();
  }

  // `model`: what the controller's world model holds of an obstacle or the table
  void on_model(FieldReader& fields, WorldModelSpec& model) {
    fields.on_section("model", [this, out = &model](YamlReader& x) {
      if (!x.has("model")) return x.accept("model");
      const SourceLoc at = x.loc("model");
      const YAML::Node node = x.child("model");
      const std::string path = x.child_path("model");
      const char* expected = "expected `known`, `unknown` or {offset: [dx, dy, dz]} (m, the model's pose minus the true one)";
      out->loc = at;
      if (node.IsScalar()) {
        const std::string v = node.as<std::string>();
        if (v == "known" || v == "unknown") out->known = v == "known";
        else d_.error(at, path, std::string(expected) + ", got `" + v + "`");
        return;
      }
      if (!node.IsMap()) {
        d_.error(at, path, expected);
        return;
      }
      YamlReader m(node, path, file_, d_);
      if (!m.has("offset")) {
        m.error("", std::string("missing required key `offset`: ") + expected);
      } else {
        const std::vector<double> v = m.numbers("offset", 3);
        if (v.size() == 3) {
          const Eigen::Vector3d o(v[0], v[1], v[2]);
          if (o.cwiseAbs().maxCoeff() > kMaxPositionM) {
            std::ostringstream os;
            os << "expected an offset of 3 numbers in [" << -kMaxPositionM << ", " << kMaxPositionM << "] (m)";
            m.error("offset", os.str());
          } else {
            out->offset = o;
          }
        }
      }
      m.finish();
    });
  }

  void read_obstacles(YamlReader& r, std::vector<ObstacleSpec>& out) {
    auto prepare = [&](FieldReader& fields, ObstacleSpec& o) {
      on_shape(fields, o.shape);
      on_model(fields, o.model);
      fields.on_section("waypoints", [this, out = &o.waypoints](YamlReader& x) { read_waypoints(x, *out); });
      on_trigger(fields, o.at);
    };
    auto after = [&](YamlReader& x, ObstacleSpec& o) {
      if (o.at.present() && o.waypoints.empty())
        d_.error(o.at.loc, x.child_path("at"),
                 "`at` sets when the obstacle's waypoints begin, but obstacle `" + o.name + "` has no waypoints");
      return true;
    };
    read_named_items(r, "obstacles", "obstacle name", out, prepare, after);
  }

  // `at: {phase: P, after_s: S}` or `at: {event: E, after_s: S}`: phase-relative timing
  // (the names are checked against the task in check_triggers)
  void on_trigger(FieldReader& fields, TriggerSpec& trigger) {
    fields.on_section("at", [this, out = &trigger](YamlReader& x) {
      if (!x.has("at")) return x.accept("at");
      const SourceLoc at = x.loc("at");
      const YAML::Node node = x.child("at");
      const std::string path = x.child_path("at");
      const char* expected =
          "expected {phase: NAME, after_s: S} or {event: NAME, after_s: S} (after_s in s, >= 0, default 0)";
      out->loc = at;
      if (!node.IsMap()) {
        d_.error(at, path, expected);
        return;
      }
      YamlReader m(node, path, file_, d_);
      const bool phase = m.has("phase"), event = m.has("event");
      if (phase && event) {
        m.error("event", std::string("give `phase` or `event`, not both: ") + expected);
      } else if (!phase && !event) {
        m.error("", std::string("missing `phase` or `event`: ") + expected);
      } else {
        out->name = m.required_string(phase ? "phase" : "event");
        if (!out->name.empty()) out->anchor = phase ? TriggerSpec::Anchor::kPhase : TriggerSpec::Anchor::kEvent;
      }
      if (phase && event) {
        m.accept("phase");
        m.accept("event");
      }
      out->after_s = m.number("after_s", 0.0, time_range());
      m.finish();
    });
  }

  // a kinematic obstacle's waypoints, at strictly increasing times
  void read_waypoints(YamlReader& r, std::vector<WaypointSpec>& out) {
    std::optional<double> last_t;
    for_each_item(r, "waypoints", [&](const YAML::Node& node, const std::string& path) {
      YamlReader w(node, path, file_, d_);
      if (!w.valid()) return;
      WaypointSpec wp;
      FieldReader fields(w);
      wp.visit(fields);
      w.finish();
      const bool has_t = w.has("t");
      if (has_t && last_t && !(wp.t > *last_t)) {
        std::ostringstream os;
        os << "waypoint times must increase strictly, got " << wp.t << " after " << *last_t;
        w.error("t", os.str());
      }
      if (has_t) last_t = wp.t;
      out.push_back(wp);
    });
  }

  void read_sensors(const YAML::Node& node, SensorSpec& s) {
    YamlReader r(node, "sensors", file_, d_);
    if (!r.valid()) return;
    // the skin rate's location, for the check against the control rate
    const YAML::Node skin = r.node()["skin_accel"];
    skin_rate_loc_ = skin.IsDefined() && skin.IsMap() && skin["rate_hz"].IsDefined() ? loc_of(skin["rate_hz"], file_) : SourceLoc{file_, 0, 0};
    FieldReader fields(r);
    s.visit(fields);
    r.finish();
  }

  void read_disturbances(YamlReader& r, SceneSpec& s) {
    std::string type;  // of the item being read
    auto prepare = [&](FieldReader& fields, DisturbanceSpec& ds) {
      on_trigger(fields, ds.at);
      fields.on_section("type", [&type, f = &fields, d = &ds](YamlReader& x) {
        require(x, "type", "impulse, pull or force_profile");
        type = x.choice("type", {"impulse", "pull", "force_profile"}, "");
        // the keys of the other types are unknown keys of this one
        if (type == "impulse") {
          d->type = DisturbanceSpec::Type::kImpulse;
        } else if (!type.empty()) {
          d->type = type == "pull" ? DisturbanceSpec::Type::kPull : DisturbanceSpec::Type::kForceProfile;
        }
        if (type != "impulse") f->leave("impulse");
        if (type == "impulse" || type.empty()) {
          f->leave("duration");
          f->leave("force");
        }
      });
    };
    auto after = [&](YamlReader& x, DisturbanceSpec& ds) {
      check_object(x, "object", s, ds.object);
      // a start time: absolute (`t`) or phase-relative (`at`), exactly one
      const bool has_t = x.has("t"), has_at = x.has("at");
      if (has_t && has_at)
        x.error("at", "give either `t` (s since the run started) or `at` (phase-relative: {phase: NAME, after_s: S} "
                      "or {event: NAME, after_s: S}), not both");
      else if (!has_t && !has_at)
        x.error("", "missing required key `t` (the start time, s) or `at` ({phase: NAME, after_s: S} or "
                    "{event: NAME, after_s: S})");
      return !type.empty();  // without a type, which keys belong is unknown
    };
    read_named_items(r, "disturbances", "disturbance name", s.disturbances, prepare, after);
  }

  void read_physics(const YAML::Node& node, PhysicsSpec& p) {
    YamlReader r(node, "physics", file_, d_);
    physics_rate_loc_ = r.has("rate_hz") ? r.loc("rate_hz") : SourceLoc{file_, 0, 0};
    FieldReader fields(r);
    p.visit(fields);
    r.finish();
  }

  // `dds`, when given: the naming is one of two; the namespace is checked where the bridge
  // is (apps/), at the location kept here
  void read_dds(const YAML::Node& node, DdsSpec& d) {
    YamlReader r(node, "dds", file_, d_);
    if (!r.valid()) return;
    if (r.has("naming")) d.naming_loc = r.loc("naming");
    if (r.has("namespace")) d.namespace_loc = r.loc("namespace");
    FieldReader fields(r);
    d.visit(fields);
    r.finish();
    if (d.naming != "dexphase" && d.naming != "ros2")
      d_.error(d.naming_loc, "dds.naming", "expected dexphase or ros2, got \"" + d.naming + "\"");
  }

  // `metrics.transition`, when given
  void read_transition(YamlReader& r, SceneSpec& s) {
    if (!r.has("transition")) return r.accept("transition");
    MetricsSpec::Transition& t = s.metrics.transition;
    YamlReader x(r.child("transition"), r.child_path("transition"), file_, d_);
    if (!x.valid()) return;
    t.present = true;
    t.loc = x.loc();
    FieldReader fields(x);
    t.visit(fields);
    x.finish();
    check_object(x, "object", s, t.object);
  }

  // --- checks across sections ---

  // the phases and events `at` names are the task's (an event: one some phase exits on),
  // and the scene has at most kMaxWorldAnchors distinct ones
  void check_triggers(const SceneSpec& s) {
    if (!notes_.has_task) return;
    std::vector<std::string> phases, events;
    for (const PhaseSpec& p : s.task.phases) {
      phases.push_back(p.name);
      for (const ExitSpec& e : p.exits)
        if (std::find(events.begin(), events.end(), e.event) == events.end()) events.push_back(e.event);
    }
    auto check = [&](const TriggerSpec& at, const std::string& path) {
      if (!at.present()) return;
      if (at.anchor == TriggerSpec::Anchor::kPhase && s.task.find_phase(at.name) == nullptr)
        d_.error(at.loc, path + ".phase", "unknown phase `" + at.name + "`" + did_you_mean(at.name, phases));
      if (at.anchor == TriggerSpec::Anchor::kEvent &&
          std::find(events.begin(), events.end(), at.name) == events.end())
        d_.error(at.loc, path + ".event",
                 "unknown event `" + at.name + "`: no phase of the task exits on it" + did_you_mean(at.name, events));
    };
    for (const DisturbanceSpec& d : s.disturbances) check(d.at, d.path + ".at");
    for (const ObstacleSpec& o : s.obstacles) check(o.at, o.path + ".at");
    const std::vector<WorldAnchor> anchors = world_anchors(s);
    if (anchors.size() > kMaxWorldAnchors) {
      const TriggerSpec* last = nullptr;
      for (const DisturbanceSpec& d : s.disturbances)
        if (d.at.present()) last = &d.at;
      for (const ObstacleSpec& o : s.obstacles)
        if (o.at.present()) last = &o.at;
      d_.error(last->loc, "at",
               std::to_string(anchors.size()) + " distinct phases and events in `at`, more than the " +
                   std::to_string(kMaxWorldAnchors) + " a scene may use");
    }
  }

  // a transition's phase is an action phase of the task
  void check_metrics(const SceneSpec& s) {
    const MetricsSpec::Transition& t = s.metrics.transition;
    if (!t.present || t.phase.empty() || !notes_.has_task) return;
    const PhaseSpec* p = s.task.find_phase(t.phase);
    if (p == nullptr) {
      std::vector<std::string> known;
      for (const auto& q : s.task.phases) known.push_back(q.name);
      d_.error(t.loc, "metrics.transition.phase", "unknown phase `" + t.phase + "`" + did_you_mean(t.phase, known));
    }
  }

  static bool object_exists(const SceneSpec& s, const std::string& name) {
    for (const auto& o : s.objects)
      if (o.name == name) return true;
    return false;
  }

  static bool whole_multiple(double rate, double base) {
    if (!(base > 0.0) || !(rate > 0.0)) return true;  // reported elsewhere
    const double k = rate / base;
    return k >= 1.0 - 1e-9 && std::abs(k - std::round(k)) <= 1e-9 * k;
  }

  void check_rates(const SceneSpec& s) {
    const double control = s.task.control_rate_hz;
    auto check = [&](double rate, const SourceLoc& loc, const std::string& path, const char* what) {
      if (whole_multiple(rate, control)) return;
      std::ostringstream os;
      os << what << " " << rate << " Hz is not a whole multiple of the control rate " << control << " Hz";
      d_.error(loc.line > 0 ? loc : control_rate_loc_, path, os.str());
    };
    check(s.physics.rate_hz, physics_rate_loc_, "physics.rate_hz", "the physics rate");
    check(s.sensors.skin_accel_rate_hz, skin_rate_loc_, "sensors.skin_accel.rate_hz",
          "the skin accelerometer rate");
  }

  std::string resolve(const std::string& rel) const {
    fs::path p(rel);
    if (p.is_relative()) p = fs::path(base_dir_.empty() ? "." : base_dir_) / p;
    std::error_code ec;
    fs::path abs = fs::absolute(p, ec);
    return (ec ? p : abs).lexically_normal().string();
  }

  std::string file_;
  std::string base_dir_;
  Diagnostics& d_;
  ReadNotes notes_;
  SourceLoc physics_rate_loc_, skin_rate_loc_, control_rate_loc_;  // line 0: not given
};

// the hand's joints as the scene names them
void check_initial_q(const HandModel& hand, const std::vector<std::pair<std::string, double>>& q,
                     const std::vector<Where>& where, Diagnostics& d) {
  std::vector<std::string> names = hand.dof_names();
  for (std::size_t i = 0; i < q.size() && i < where.size(); ++i) {
    const std::string& joint = q[i].first;
    const int j = hand.joint_index(joint);
    if (j < 0) {
      d.error(where[i].loc, where[i].path, "unknown joint `" + joint + "`" + did_you_mean(joint, names));
      continue;
    }
    const Joint& jt = hand.joints()[static_cast<std::size_t>(j)];
    if (jt.type == JointType::kFixed) {
      d.error(where[i].loc, where[i].path, "joint `" + joint + "` is fixed and has no position to set");
      continue;
    }
    if (jt.is_follower()) {
      const std::string& leader = hand.joints()[static_cast<std::size_t>(jt.mimic_of)].name;
      d.error(where[i].loc, where[i].path,
              "joint `" + joint + "` mimics `" + leader + "` and moves with it; set `" + leader + "` instead");
      continue;
    }
    if (jt.lower < jt.upper && (q[i].second < jt.lower || q[i].second > jt.upper)) {
      std::ostringstream os;
      os << "initial position " << q[i].second << " is outside the joint's limits [" << jt.lower << ", "
         << jt.upper << "]";
      d.error(where[i].loc, where[i].path, os.str());
    }
  }
}

// joints the scene does not place start at 0, or at the nearest limit when 0 is outside
// them: appended to the scene's initial_q, which the simulator and the controller start from
void clamp_default_q(const HandModel& hand, HandSpec& h, Diagnostics& d) {
  std::vector<std::string> clamped;
  const std::size_t given = h.initial_q.size();
  for (int i = 0; i < hand.dof(); ++i) {
    const Joint& j = hand.dof_joint(i);
    bool placed = false;
    for (std::size_t k = 0; k < given && !placed; ++k) placed = h.initial_q[k].first == j.name;
    if (placed || !(j.lower < j.upper) || (j.lower <= 0.0 && 0.0 <= j.upper)) continue;
    const double q0 = j.lower > 0.0 ? j.lower : j.upper;
    h.initial_q.emplace_back(j.name, q0);
    std::ostringstream os;
    os << j.name << " [" << j.lower << ", " << j.upper << "] starts at " << q0;
    clamped.push_back(os.str());
  }
  if (clamped.empty()) return;
  std::string list;
  for (const std::string& c : clamped) list += (list.empty() ? "" : ", ") + c;
  d.warning(h.loc, "hand.initial_q",
            std::to_string(clamped.size()) + (clamped.size() == 1 ? " joint" : " joints") +
                " not in hand.initial_q cannot start at 0, which is outside its limits; started at the nearest "
                "limit: " + list);
}

std::string stem_of(const std::string& name) {
  const std::string stem = fs::path(name).stem().string();
  return stem.empty() ? std::string("scene") : stem;
}

// preparse_scene_file's documents, by text
std::mutex g_preparsed_mutex;
std::map<std::string, YAML::Node>& preparsed() {
  static std::map<std::string, YAML::Node> documents;
  return documents;
}

std::optional<YAML::Node> take_preparsed(const std::string& text) {
  std::lock_guard<std::mutex> lock(g_preparsed_mutex);
  auto it = preparsed().find(text);
  if (it == preparsed().end()) return std::nullopt;
  YAML::Node doc = it->second;
  preparsed().erase(it);
  return doc;
}

LoadedScene load_from_text(const std::string& text, const std::string& file, const std::string& base_dir,
                           const LoadOptions& options, const std::string& absolute_file) {
  LoadedScene out;
  Diagnostics& d = out.diagnostics;
  out.spec.file = absolute_file;
  out.spec.name = stem_of(file);

  // syntax, within the size, depth and element limits (a kept document passed them, and
  // has no duplicate key of its own)
  std::optional<YAML::Node> doc = take_preparsed(text);
  const bool keys_checked = doc.has_value();
  if (!doc) doc = parse_yaml_document(text, file, d);
  if (!doc) return out;
  if (!doc->IsDefined() || doc->IsNull()) {
    d.error(SourceLoc{file, 0, 0}, "", "the scene is empty; expected a map with `hand` and `task`");
    return out;
  }
  YAML::Node root = *doc;
  if (!root.IsMap()) {
    d.error(loc_of(root, file), "", "expected a map with `hand` and `task`, got " + scene::shown(root));
    return out;
  }

  // overrides, then everything else reads the overridden tree
  const std::vector<scene::AppliedOverride> applied = scene::apply_overrides(root, options.overrides, d);
  if (keys_checked)
    scene::check_override_duplicate_keys(applied, file, d);
  else
    scene::check_duplicate_keys(root, file, d);

  SceneReader reader(file, base_dir, d);
  reader.read(root, out.spec);

  // the hand
  if (options.load_hand && !out.spec.hand.urdf.empty()) {
    std::string urdf_text;
    const std::string why = read_text_file(out.spec.hand.urdf, urdf_text);
    if (!why.empty()) {
      d.error(reader.notes().urdf, "hand.urdf", "cannot read the URDF file " + out.spec.hand.urdf + ": " + why);
    } else {
      try {
        HandLoadOptions hand_options;
        hand_options.fingers = out.spec.hand.fingers;
        hand_options.package_path = out.spec.hand.package_path;
        hand_options.collision = out.spec.hand.collision;
        hand_options.collision_locs = out.spec.hand.collision_locs;
        hand_options.joint_limits = out.spec.hand.joint_limits;
        hand_options.joint_limit_locs = out.spec.hand.joint_limit_locs;
        hand_options.max_hull_vertices = out.spec.hand.max_hull_vertices;
        hand_options.mesh_per_part = out.spec.hand.mesh_per_part;
        hand_options.palm_link = out.spec.hand.palm_link;
        hand_options.default_density_kg_m3 = out.spec.hand.default_density;
        hand_options.warnings = &d;
        out.hand = HandModel::from_urdf_string(urdf_text, out.spec.hand.urdf, hand_options);
      } catch (const LoadError& e) {
        d.append(e.diagnostics());
      } catch (const std::exception& e) {
        d.error(reader.notes().urdf, "hand.urdf", std::string("cannot load the hand: ") + e.what());
      }
    }
    if (out.hand) {
      check_initial_q(*out.hand, out.spec.hand.initial_q, reader.notes().initial_q, d);
      clamp_default_q(*out.hand, out.spec.hand, d);
    }
  }

  // the task's structure (and, with a hand, its plugins' params)
  const Registry* registry = nullptr;
  if (out.hand) registry = options.registry ? options.registry : &Registry::builtin();
  if (reader.notes().has_task) {
    try {
      check_task(out.spec.task, out.hand ? &*out.hand : nullptr, registry, d);
    } catch (const std::exception& e) {
      d.error(out.spec.task.loc, "task", std::string("internal error while checking the task: ") + e.what());
    }
  }

  // obstacle names the task refers to (link_clearance), as every runner needs them
  if (reader.notes().has_task) check_geometry_names(out.spec, d);

  scene::attribute_to_overrides(d, applied);
  return out;
}

}  // namespace

LoadedScene load_scene_string(const std::string& yaml, const std::string& source_name, const std::string& base_dir,
                              const LoadOptions& options) {
  try {
    return load_from_text(yaml, source_name, base_dir, options, "");
  } catch (const std::exception& e) {
    // a last line of defence: bad input must never escape as an exception
    LoadedScene out;
    out.diagnostics.error(SourceLoc{source_name, 0, 0}, "", std::string("internal error: ") + e.what());
    return out;
  }
}

bool preparse_scene_file(const std::string& file) {
  std::string text;
  if (!read_text_file(file, text).empty()) return false;
  Diagnostics d;
  std::optional<YAML::Node> doc;
  try {
    doc = parse_yaml_document(text, file, d);
  } catch (const std::exception&) {
    return false;
  }
  if (!doc || d.has_errors()) return false;
  // a document with a duplicate key is not kept: its loads report it as any load does
  scene::check_duplicate_keys(*doc, file, d);
  if (d.has_errors()) return false;
  std::lock_guard<std::mutex> lock(g_preparsed_mutex);
  preparsed()[text] = *doc;
  return true;
}

std::size_t preparsed_scene_count() {
  std::lock_guard<std::mutex> lock(g_preparsed_mutex);
  return preparsed().size();
}

LoadedScene load_scene_file(const std::string& file, const LoadOptions& options) {
  std::string text;
  const std::string why = read_text_file(file, text);
  if (!why.empty()) {
    LoadedScene out;
    out.diagnostics.error(SourceLoc{file, 0, 0}, "", "cannot read the scene file: " + why);
    return out;
  }
  std::error_code ec;
  fs::path abs = fs::absolute(file, ec);
  const std::string absolute = (ec ? fs::path(file) : abs).lexically_normal().string();
  try {
    return load_from_text(text, file, fs::path(absolute).parent_path().string(), options, absolute);
  } catch (const std::exception& e) {
    LoadedScene out;
    out.diagnostics.error(SourceLoc{file, 0, 0}, "", std::string("internal error: ") + e.what());
    return out;
  }
}

}  // namespace dexphase::control
