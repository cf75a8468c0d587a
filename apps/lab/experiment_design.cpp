#include "lab/experiment.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "dexphase/control/core/registry.hpp"

namespace dexphase::apps::experiment {

const std::vector<std::string> kEvents = {"object_world_contact", "link_collision", "mechanical_disturbance",
                                          "object_slip"};

const std::vector<Case> kVariants = {
    {"object_slip", "smooth"}, {"mechanical_disturbance", "weak"}, {"link_collision", "compliant"}};

std::string RunSpec::id() const {
  char buf[128];
  const std::string e = variant.empty() ? event : event + "-" + variant;
  std::snprintf(buf, sizeof buf, "%s_%s_%g_s%d", e.c_str(), object.c_str(), speed, seed);
  return buf;
}

std::optional<std::string> world_model_yaml(const std::string& arg) {
  if (arg == "known" || arg == "unknown") return arg;
  const std::string prefix = "offset:";
  if (arg.rfind(prefix, 0) != 0) return std::nullopt;
  const std::vector<std::string> parts = split(arg.substr(prefix.size()), ',');
  if (parts.size() != 3) return std::nullopt;
  std::string out = "{offset: [";
  for (std::size_t i = 0; i < 3; ++i) {
    char* end = nullptr;
    const double v = std::strtod(parts[i].c_str(), &end);
    if (end == parts[i].c_str() || *end != '\0' || !std::isfinite(v) || std::abs(v) > 1.0) return std::nullopt;
    out += (i ? ", " : "") + num(v);
  }
  return out + "]}";
}

namespace {

std::string vec(const Eigen::Vector3d& v) { return "[" + num(v.x()) + ", " + num(v.y()) + ", " + num(v.z()) + "]"; }

// Soft object: a contact spring in series with the fingertip skin, the table and the step.
const char* kSoftContact = "{stiffness: 1500, damping: 1}";
// Compliant post (link_collision/compliant): a contact spring in series with the rigid
// link, a softer collision at the same speed (its torque residual within 10 ms is a sixth
// to a quarter of the rigid post's: docs/event-detection.md)
const char* kCompliantPost = "{stiffness: 600, damping: 0.5}";
// Smooth slip (object_slip/smooth): the cube's friction lowered and a pull that grows
// as a half sine from 0 over `creep`'s duration, no jolt
const char* kSmoothFriction = "0.3";

}  // namespace

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, sep))
    if (!item.empty()) out.push_back(item);
  return out;
}

std::string num(double v) {
  char buf[48];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

std::vector<control::Override> base_overrides(const Figure4Args& args, const RunSpec& r) {
  std::vector<control::Override> o;
  // the world model first: a --set may still change one obstacle's
  if (const std::optional<std::string> m = world_model_yaml(args.world_model)) {
    o.push_back({"obstacles.wall.model", *m});
    o.push_back({"obstacles.post.model", *m});
  }
  for (const std::string& s : args.sets) o.push_back(control::parse_override(s));
  o.push_back({"task.phases.Carry.trajectory.velocity", "[" + num(r.speed) + ", 0, 0]"});
  if (r.object == "soft") o.push_back({"objects.object.contact", kSoftContact});
  o.push_back({"physics.seed", std::to_string(r.seed)});
  return o;
}

std::optional<control::LoadedScene> load(const std::string& file, std::vector<control::Override> overrides,
                                         std::string& error) {
  control::LoadOptions options;
  options.overrides = std::move(overrides);
  options.registry = &control::Registry::builtin();
  control::LoadedScene scene = control::load_scene_file(file, options);
  if (!scene.ok()) {
    error = scene.diagnostics.str();
    return std::nullopt;
  }
  return scene;
}

std::vector<control::Override> event_overrides(const RunSpec& r, const CarryStart& c, const control::SceneSpec& spec) {
  std::vector<control::Override> o;
  const double due = c.t + kEventAfterCarry;
  const double gap = r.speed * kEventAfterCarry;  // travel from the carry start to the event
  auto obstacle = [&](const std::string& name) -> const control::ObstacleSpec* {
    for (const auto& ob : spec.obstacles)
      if (ob.name == name) return &ob;
    return nullptr;
  };
  if (r.event == "object_world_contact") {
    // from the table up to 8 mm above the cube's bottom: below the fingertips
    const control::ObstacleSpec* wall = obstacle("wall");
    const double w = wall ? wall->shape.size_m.x() : 0.01;
    const double h = c.object_bottom_z + 0.008;
    const Eigen::Vector3d p(c.object_W.x() + c.object_half_x + gap + 0.5 * w, c.object_W.y(), 0.5 * h);
    o.push_back({"obstacles.wall.pose.position", vec(p)});
    o.push_back({"obstacles.wall.shape.size", "[" + num(w) + ", 0.06, " + num(h) + "]"});
    // Where it stands, the wall reaches the leading fingertip as long as the cube is not
    // yet lifted (it is cut to the lifted cube's lower part): it waits beside the hand
    // and slides in along y once the lift has raised the fingertips above it, to stand
    // still from kWallInPlace before the carry on
    const Eigen::Vector3d away = p + Eigen::Vector3d(0, kWallAside, 0);
    o.push_back({"obstacles.wall.waypoints", "[{t: 0, position: " + vec(away) + "}, {t: " +
                                                 num(c.t - kWallInPlace - kWallSlide) + ", position: " + vec(away) +
                                                 "}, {t: " + num(c.t - kWallInPlace) + ", position: " + vec(p) + "}]"});
  } else if (r.event == "link_collision") {
    // ahead of the right finger's middle joint, at its height
    const control::ObstacleSpec* post = obstacle("post");
    const double w = post ? post->shape.size_m.x() : 0.01;
    const double h = post ? post->shape.size_m.z() : 0.03;
    // where the finger first meets it, moved on by the travel of that point until due
    const Eigen::Vector3d p(c.post_contact_x + c.post_speed_ratio * gap + 0.5 * w, c.knuckle_W.y(),
                            c.knuckle_W.z() - 0.005 + 0.5 * h);
    o.push_back({"obstacles.post.pose.position", vec(p)});
    if (r.variant == "compliant") o.push_back({"obstacles.post.contact", kCompliantPost});
  } else if (r.event == "mechanical_disturbance") {
    o.push_back({"disturbances.strike.t", num(due)});
    if (r.variant == "weak") o.push_back({"disturbances.strike.impulse", "[0, 0, 0.006]"});
  } else if (r.event == "object_slip" && r.variant == "smooth") {
    // the pull starts early enough for the slip to begin about when due
    o.push_back({"objects.object.friction", kSmoothFriction});
    o.push_back({"disturbances.creep.t", num(due - kCreepLead)});
  } else if (r.event == "object_slip") {
    o.push_back({"disturbances.pull.t", num(due)});
  }
  return o;
}

}  // namespace dexphase::apps::experiment
