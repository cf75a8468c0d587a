// HandModel from URDF (urdfdom), its hash and its kinematics.
//
// Conventions chosen here (see scenes/hands/README.md):
// - continuous joints are revolute joints with limits -inf/+inf;
// - planar and floating joints are refused;
// - a <mimic joint="L" multiplier="m" offset="o"/> joint is a follower: it is no entry
//   of q, it moves as q = m q_L + o with its leader L, which must be a revolute,
//   continuous or prismatic joint that mimics nothing itself (chains are refused, with the
//   composed multiplier and offset to write instead); the kinds may differ (a prismatic
//   joint may follow a revolute one), multiplier and offset are finite numbers (1 and 0
//   when absent), and its own limits bound it in the simulator, not q (a warning when
//   the leader's range would take it outside them);
// - a link that moves (a moving joint on its path from the root) without an <inertial>,
//   or with mass 0, gets one from its collision shapes at the scene's density (default
//   1000 kg/m^3; each primitive in closed form, combined about their common centre with
//   the parallel axis theorem), or 1 g in a 5 mm sphere at its origin without shapes: one
//   warning per hand lists them. A negative mass is refused;
// - a moving joint with effort limit 0 has no torque limit (one warning lists them);
// - a zero-size collision shape on the root or a link fixed to its parent (a marker) is
//   ignored with a warning;
// - links joined by fixed joints are one rigid body (`Link::body`, the one nearest the
//   root), as physics engines merge them; the palm is the palm link (default the root)
//   with the links fixed to it, and belongs to no finger;
// - fingers are the ones the scene declares, else the chains from the palm to every leaf
//   below it with a moving joint on the path; a pad normal not declared is the direction
//   the tip point moves when the finger's last joint flexes at q = 0 (-z if it does not);
// - collision geometry is box, cylinder or sphere, each size in (0, 10] m, or a mesh
//   (STL, OBJ, COLLADA; model/mesh.hpp says how its file is found), which becomes its
//   convex hull of at most `max_hull_vertices` vertices (a warning says when a cap cut
//   some); a scene's `hand.collision` replaces a link's geometry, and that link's
//   <collision> elements, meshes included, are not read;
// - a joint whose lower and upper limits are equal is refused (it could not move: make it
//   fixed), and so is a value urdfdom cannot read (urdfdom itself drops it, or reads 0);
// - the text is at most 16 MiB, 64 elements deep and 100000 elements long.
#include "dexphase/control/model/hand_model.hpp"

#include <console_bridge/console.h>
#include <urdf_parser/urdf_parser.h>

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <cctype>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include "dexphase/control/spec/diagnostics.hpp"
#include "dexphase/control/spec/text_file.hpp"
#include "dexphase/control/spec/yaml_reader.hpp"
#include "model/mesh.hpp"
#include "model/urdf_text_index.hpp"

namespace dexphase::control {
namespace {

constexpr const char* kHandPath = "hand";
constexpr int kMaxDepth = 64;                 // of nested elements; TinyXML recurses once per level
constexpr std::size_t kMaxElements = 100000;  // start tags in the whole text
constexpr double kMaxShapeSize_m = 10.0;      // a collision shape's radius, length or side

// --- urdfdom's console output, captured while one parse runs ---

// console_bridge keeps one process-global handler: loads are serialised so that two
// threads do not swap each other's handler.
std::mutex& console_mutex() {
  static std::mutex m;
  return m;
}

class ConsoleCapture : public console_bridge::OutputHandler {
 public:
  ConsoleCapture() { console_bridge::useOutputHandler(this); }
  ~ConsoleCapture() override { console_bridge::restorePreviousOutputHandler(); }
  ConsoleCapture(const ConsoleCapture&) = delete;
  ConsoleCapture& operator=(const ConsoleCapture&) = delete;

  void log(const std::string& text, console_bridge::LogLevel level, const char* /*filename*/,
           int /*line*/) override {
    if (level >= console_bridge::CONSOLE_BRIDGE_LOG_ERROR) errors.push_back(text);
    else if (level >= console_bridge::CONSOLE_BRIDGE_LOG_WARN) warnings.push_back(text);
  }

  std::vector<std::string> errors;
  std::vector<std::string> warnings;
};

std::string join(const std::vector<std::string>& parts, const char* sep) {
  std::string out;
  for (const auto& p : parts) {
    if (!out.empty()) out += sep;
    out += p;
  }
  return out;
}

// parse with urdfdom; on failure returns null and fills `why` with what urdfdom said.
// urdfdom also returns a model after some errors, having dropped or zeroed what it could
// not read: `errors` gets every error it reported.
urdf::ModelInterfaceSharedPtr parse_urdf(const std::string& text, std::string& why, std::vector<std::string>& errors) {
  std::lock_guard<std::mutex> lock(console_mutex());
  ConsoleCapture capture;
  urdf::ModelInterfaceSharedPtr model;
  try {
    model = urdf::parseURDF(text);
  } catch (const std::exception& e) {
    capture.errors.emplace_back(e.what());
    model.reset();
  }
  if (!model) {
    why = join(capture.errors.empty() ? capture.warnings : capture.errors, "; ");
    if (why.empty()) why = "urdfdom gave no reason";
  }
  errors = capture.errors;
  return model;
}

Eigen::Isometry3d to_isometry(const urdf::Pose& pose) {
  Eigen::Quaterniond r(pose.rotation.w, pose.rotation.x, pose.rotation.y, pose.rotation.z);
  r.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = r.toRotationMatrix();
  X.translation() = Eigen::Vector3d(pose.position.x, pose.position.y, pose.position.z);
  return X;
}

std::string fmt(double v) {
  std::ostringstream os;
  os << v;
  return os.str();
}

// where an element sits, for diagnostics
class Locator {
 public:
  Locator(const std::string& text, std::string file) : index_(text), file_(std::move(file)) {}
  SourceLoc file() const { return {file_, 0, 0}; }
  SourceLoc link(const std::string& name) const { return at(index_.link(name)); }
  SourceLoc joint(const std::string& name) const { return at(index_.joint(name)); }
  // the `k`th element at `path` inside a link or joint, else the link or joint itself
  SourceLoc inner(const detail::UrdfElementLoc* e, const std::string& path, std::size_t k = 0) const {
    if (e == nullptr) return file();
    const auto found = e->find(path);
    return k < found.size() ? SourceLoc{file_, found[k]->line, found[k]->col} : at(e);
  }
  const detail::UrdfTextIndex& index() const { return index_; }
  // document order of a joint; joints the scan missed go last
  int joint_order(const std::string& name) const {
    const auto* e = index_.joint(name);
    return e ? e->order : std::numeric_limits<int>::max();
  }
  int link_order(const std::string& name) const {
    const auto* e = index_.link(name);
    return e ? e->order : std::numeric_limits<int>::max();
  }

 private:
  SourceLoc at(const detail::UrdfElementLoc* e) const {
    return e ? SourceLoc{file_, e->line, e->col} : SourceLoc{file_, 0, 0};
  }
  detail::UrdfTextIndex index_;
  std::string file_;
};

// the `nth` collision geometry of link `name` in the text, else the link
SourceLoc collision_loc(const Locator& loc, const std::string& name, std::size_t nth) {
  const detail::UrdfElementLoc* e = loc.index().link(name);
  if (e == nullptr) return loc.file();
  std::size_t k = 0;
  for (const auto& inner : e->inner) {
    if (inner.path.rfind("collision/geometry/", 0) != 0 || inner.path.find('/', 19) != std::string::npos) continue;
    if (k++ == nth) return {loc.file().file, inner.line, inner.col};
  }
  return loc.link(name);
}

// Where urdfdom's complaint about a link or joint points: the child element it names
// ("Could not parse collision element ..."), narrowed to the one whose attributes hold the
// value it quotes ("radius [nan]"); else the link or joint itself.
SourceLoc unread_element_loc(const Locator& loc, bool is_link, const std::string& name, const std::string& what) {
  const detail::UrdfElementLoc* e = is_link ? loc.index().link(name) : loc.index().joint(name);
  const SourceLoc whole = is_link ? loc.link(name) : loc.joint(name);
  if (e == nullptr) return whole;
  std::string tag;
  for (const char* t : {"collision", "visual", "inertia", "inertial", "limit", "axis", "origin", "dynamics",
                        "calibration", "safety_controller", "mimic"})
    if (what.find(std::string("parse ") + t + " element") != std::string::npos ||
        what.find(std::string(t) + " element") != std::string::npos) {
      tag = t;
      break;
    }
  if (tag.empty()) return whole;
  // the quoted value, e.g. `radius [nan]`
  std::string key, value;
  const std::size_t open = what.find(" [");
  if (open != std::string::npos) {
    const std::size_t close = what.find(']', open);
    const std::size_t start = what.rfind(' ', open - 1);
    key = what.substr(start == std::string::npos ? 0 : start + 1, open - (start == std::string::npos ? 0 : start + 1));
    if (close != std::string::npos) value = what.substr(open + 2, close - open - 2);
  }
  const detail::UrdfInnerElement* first = nullptr;
  for (const auto& inner : e->inner) {
    const bool in_tag = inner.path == tag || inner.path.rfind(tag + "/", 0) == 0 ||
                        (inner.path.size() > tag.size() &&
                         inner.path.compare(inner.path.size() - tag.size() - 1, tag.size() + 1, "/" + tag) == 0);
    if (!in_tag) continue;
    if (first == nullptr) first = &inner;
    std::string v;
    if (!key.empty() && inner.attribute(key, v) && v == value) return {loc.file().file, inner.line, inner.col};
  }
  return first ? SourceLoc{loc.file().file, first->line, first->col} : whole;
}

// <mimic> as written: urdfdom refuses a bad number or a missing leader without saying
// where, and the whole file with it
void check_mimic_text(const Locator& loc, Diagnostics& diag) {
  for (const detail::UrdfElementLoc& e : loc.index().joints()) {
    const std::string path = "hand.joint." + e.name + ".mimic";
    for (const detail::UrdfInnerElement* m : e.find("mimic")) {
      const SourceLoc at{loc.file().file, m->line, m->col};
      std::string leader;
      if (!m->attribute("joint", leader) || leader.empty())
        diag.error(at, path,
                   "<mimic> names no leader; expected <mimic joint=\"LEADER\" multiplier=\"M\" offset=\"O\"/>");
      for (const char* key : {"multiplier", "offset"}) {
        std::string raw;
        if (!m->attribute(key, raw)) continue;
        char* end = nullptr;
        const double v = std::strtod(raw.c_str(), &end);
        if (!raw.empty() && end != nullptr && *end == '\0' && std::isfinite(v)) continue;
        diag.error(at, path,
                   std::string("mimic ") + key + " \"" + raw +
                       "\" is not a finite number; expected q = multiplier * q_leader + offset with numbers");
      }
    }
  }
}

// keeps the first of each value, in order
void drop_repeats(std::vector<int>& v) {
  std::vector<int> out;
  for (const int x : v)
    if (std::find(out.begin(), out.end(), x) == out.end()) out.push_back(x);
  v = std::move(out);
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

std::string default_finger_name(const std::string& tip_link) {
  for (const char* suffix : {"_tip_link", "_tip"}) {
    const std::string s(suffix);
    if (ends_with(tip_link, s) && tip_link.size() > s.size()) return tip_link.substr(0, tip_link.size() - s.size());
  }
  return tip_link;
}

// --- canonical text for the hash ---

// numbers rounded so that last-bit differences between math libraries do not show
std::string canon(double v) {
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  if (std::isnan(v)) return "nan";
  if (std::abs(v) < 1e-12) v = 0.0;
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.12g", v);
  return buf;
}

void canon_vec(std::ostringstream& os, const Eigen::Vector3d& v) {
  os << ' ' << canon(v.x()) << ' ' << canon(v.y()) << ' ' << canon(v.z());
}

void canon_pose(std::ostringstream& os, const Eigen::Isometry3d& X) {
  canon_vec(os, X.translation());
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) os << ' ' << canon(X.linear()(r, c));
}

const char* type_name(JointType t) {
  switch (t) {
    case JointType::kRevolute: return "revolute";
    case JointType::kPrismatic: return "prismatic";
    case JointType::kFixed: return "fixed";
  }
  return "?";
}

std::uint64_t fnv1a64(const std::string& s) {
  std::uint64_t h = 0xcbf29ce484222325ULL;
  for (const char c : s) {
    h ^= static_cast<std::uint8_t>(c);
    h *= 0x100000001b3ULL;
  }
  return h;
}

// --- mass properties assumed for a link the URDF gives no mass ---

constexpr double kDefaultMass_kg = 1e-3;       // a link without collision geometry: 1 g ...
constexpr double kDefaultRadius_m = 5e-3;      // ... spread over a sphere of 5 mm radius at its origin

// a solid's mass, centre of mass and inertia about that centre, in the link frame
struct MassProperties {
  double mass_kg = 0.0;
  Eigen::Vector3d c_L = Eigen::Vector3d::Zero();
  Eigen::Matrix3d I_L = Eigen::Matrix3d::Zero();  // about c, in L's axes (kg m^2)
};

MassProperties solid_sphere(double mass_kg, double radius_m, const Eigen::Vector3d& c_L) {
  MassProperties m;
  m.mass_kg = mass_kg;
  m.c_L = c_L;
  m.I_L = Eigen::Matrix3d::Identity() * (0.4 * mass_kg * radius_m * radius_m);
  return m;
}

// A shape of uniform density, in the link frame; false for a shape this cannot measure.
// Box, cylinder, sphere and capsule in closed form; a mesh by its convex hull's volume,
// centroid and inertia (tetrahedra).
bool shape_mass_properties(const Shape& s, double density_kg_m3, MassProperties& out) {
  constexpr double kPi = 3.14159265358979323846;
  double m = 0.0;
  Eigen::Vector3d I_S = Eigen::Vector3d::Zero();  // principal moments in the shape frame
  switch (s.type) {
    case Shape::Type::kBox: {
      const double x = s.size.x(), y = s.size.y(), z = s.size.z();
      m = density_kg_m3 * x * y * z;
      I_S = m / 12.0 * Eigen::Vector3d(y * y + z * z, x * x + z * z, x * x + y * y);
      break;
    }
    case Shape::Type::kCylinder: {
      const double r = s.size.x(), h = s.size.y();
      m = density_kg_m3 * kPi * r * r * h;
      const double across = m * (3.0 * r * r + h * h) / 12.0;
      I_S = Eigen::Vector3d(across, across, 0.5 * m * r * r);
      break;
    }
    case Shape::Type::kSphere: {
      const double r = s.size.x();
      m = density_kg_m3 * 4.0 / 3.0 * kPi * r * r * r;
      I_S = Eigen::Vector3d::Constant(0.4 * m * r * r);
      break;
    }
    case Shape::Type::kCapsule: {
      // a cylinder of length h and two hemispheres of radius r, axis z
      const double r = s.size.x(), h = s.size.y();
      const double m_cyl = density_kg_m3 * kPi * r * r * h;
      const double m_caps = density_kg_m3 * 4.0 / 3.0 * kPi * r * r * r;
      m = m_cyl + m_caps;
      const double across = m_cyl * (h * h / 12.0 + r * r / 4.0) + m_caps * (0.4 * r * r + h * h / 4.0 + 3.0 * h * r / 8.0);
      I_S = Eigen::Vector3d(across, across, 0.5 * m_cyl * r * r + 0.4 * m_caps * r * r);
      break;
    }
    case Shape::Type::kMesh: {
      // the hull as a solid: its own centroid and inertia, in the shape frame
      if (!s.mesh) return false;
      const ConvexMesh::MassProperties h = s.mesh->mass_properties();
      if (!(h.volume_m3 > 0.0)) return false;
      const Eigen::Matrix3d R_LS = s.X_LS.linear();
      out.mass_kg = density_kg_m3 * h.volume_m3;
      out.c_L = s.X_LS * h.centroid;
      out.I_L = R_LS * (density_kg_m3 * h.inertia) * R_LS.transpose();
      return out.mass_kg > 0.0;
    }
  }
  if (!(m > 0.0)) return false;
  const Eigen::Matrix3d R_LS = s.X_LS.linear();
  out.mass_kg = m;
  out.c_L = s.X_LS.translation();
  out.I_L = R_LS * I_S.asDiagonal() * R_LS.transpose();
  return true;
}

// the parts as one body: total mass, common centre, inertia about it (parallel axes)
MassProperties composite(const std::vector<MassProperties>& parts) {
  MassProperties out;
  for (const MassProperties& p : parts) {
    out.mass_kg += p.mass_kg;
    out.c_L += p.mass_kg * p.c_L;
  }
  if (!(out.mass_kg > 0.0)) return out;
  out.c_L /= out.mass_kg;
  for (const MassProperties& p : parts) {
    const Eigen::Vector3d d = p.c_L - out.c_L;
    out.I_L += p.I_L + p.mass_kg * (d.squaredNorm() * Eigen::Matrix3d::Identity() - d * d.transpose());
  }
  return out;
}

// the inertial of a link from its collision shapes, or the small default; false for the default
bool assumed_inertial(const Link& l, double density_kg_m3, Inertial& out) {
  std::vector<MassProperties> parts;
  for (const Shape& s : l.collisions) {
    MassProperties p;
    if (shape_mass_properties(s, density_kg_m3, p)) parts.push_back(p);
  }
  const bool measured = !parts.empty();
  const MassProperties m =
      measured ? composite(parts) : solid_sphere(kDefaultMass_kg, kDefaultRadius_m, Eigen::Vector3d::Zero());
  out.mass_kg = m.mass_kg;
  out.X_LC = Eigen::Isometry3d::Identity();
  out.X_LC.translation() = m.c_L;
  out.inertia_C = m.I_L;
  return measured;
}

std::vector<std::string> link_names_of(const HandModel& hand) {
  std::vector<std::string> out;
  for (const Link& l : hand.links()) out.push_back(l.name);
  return out;
}

std::string grams(double kg) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3g g", kg * 1e3);
  return buf;
}

// The diagnostics as a reader meets them: each file's in line order (the checks above go
// by the tree, links then joints), files in the order they first appear; the file-level
// ones (line 0) first within their file.
Diagnostics in_file_order(const Diagnostics& d) {
  std::vector<Diagnostic> items = d.items();
  std::map<std::string, std::size_t> file_rank;
  for (const Diagnostic& x : items) file_rank.emplace(x.loc.file, file_rank.size());
  std::stable_sort(items.begin(), items.end(), [&](const Diagnostic& a, const Diagnostic& b) {
    const std::size_t fa = file_rank.at(a.loc.file), fb = file_rank.at(b.loc.file);
    if (fa != fb) return fa < fb;
    return a.loc.line != b.loc.line ? a.loc.line < b.loc.line : a.loc.col < b.loc.col;
  });
  Diagnostics out;
  for (Diagnostic& x : items) out.add(std::move(x));
  return out;
}

}  // namespace

// --- loading ---

HandModel HandModel::from_urdf_file(const std::string& path, const HandLoadOptions& options) {
  std::string text;
  const std::string why = read_text_file(path, text);
  if (!why.empty()) {
    Diagnostics d;
    d.error({path, 0, 0}, kHandPath, "cannot read the URDF file: " + why);
    throw LoadError(std::move(d));
  }
  return from_urdf_string(text, path, options);
}

HandModel HandModel::from_urdf_string(const std::string& urdf_text, const std::string& source_name,
                                      const HandLoadOptions& options) {
  const std::vector<FingerHint>& hints = options.fingers;
  Diagnostics diag;
  // what urdfdom (TinyXML) must not see: too much, too deep, or not XML at all
  if (urdf_text.size() > kMaxInputFileBytes) {
    diag.error({source_name, 0, 0}, kHandPath,
               "the URDF is " + std::to_string(urdf_text.size()) + " bytes, more than the limit of " +
                   describe_bytes(kMaxInputFileBytes));
    throw LoadError(std::move(diag));
  }
  std::size_t start = urdf_text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // a UTF-8 byte order mark
  while (start < urdf_text.size() && std::isspace(static_cast<unsigned char>(urdf_text[start]))) ++start;
  if (start == urdf_text.size()) {
    diag.error({source_name, 0, 0}, kHandPath, "the URDF file is empty; expected XML with a <robot> element");
    throw LoadError(std::move(diag));
  }
  if (urdf_text[start] != '<') {
    const std::size_t end = std::min(urdf_text.find('\n', start), start + 20);
    diag.error({source_name, 0, 0}, kHandPath,
               "not an XML file: a URDF starts with `<?xml` or `<robot`, this one with `" +
                   urdf_text.substr(start, end - start) + "`");
    throw LoadError(std::move(diag));
  }
  const Locator loc(urdf_text, source_name);
  if (loc.index().elements() > kMaxElements) {
    diag.error(loc.file(), kHandPath,
               "more than " + std::to_string(kMaxElements) + " XML elements; expected at most " +
                   std::to_string(kMaxElements));
    throw LoadError(std::move(diag));
  }
  if (loc.index().max_depth() > kMaxDepth) {
    const auto [line, col] = loc.index().first_at_depth(kMaxDepth + 1);
    diag.error({source_name, line, col}, kHandPath,
               "XML elements nested deeper than " + std::to_string(kMaxDepth) + " levels; expected at most " +
                   std::to_string(kMaxDepth));
    throw LoadError(std::move(diag));
  }
  check_mimic_text(loc, diag);
  if (diag.has_errors()) throw LoadError(std::move(diag));
  std::string why;
  std::vector<std::string> urdfdom_errors;
  const urdf::ModelInterfaceSharedPtr model = parse_urdf(urdf_text, why, urdfdom_errors);
  if (!model) {
    diag.error({source_name, 0, 0}, kHandPath, "cannot parse URDF: " + why);
    throw LoadError(std::move(diag));
  }

  // values urdfdom could not read: it reads a bad <mass> as 0 and drops a bad collision
  // or inertia, saying only which link. Masses are checked here from the text, so that
  // the message shows the value; the rest is reported as urdfdom says it, at the link.
  std::set<std::string> unread_links;  // their inertial or collision was not read
  {
    std::vector<urdf::LinkSharedPtr> all;
    model->getLinks(all);
    for (const auto& l : all) {
      const detail::UrdfElementLoc* e = loc.index().link(l->name);
      if (e == nullptr) continue;
      for (const detail::UrdfInnerElement* m : e->find("inertial/mass")) {
        std::string raw;
        m->attribute("value", raw);
        char* end = nullptr;
        const double v = std::strtod(raw.c_str(), &end);
        if (!raw.empty() && end != nullptr && *end == '\0' && std::isfinite(v)) continue;
        diag.error({source_name, m->line, m->col}, "hand.link." + l->name + ".inertial.mass",
                   "expected a mass in kg, a number > 0, got \"" + raw + "\"");
        unread_links.insert(l->name);
      }
    }
    std::vector<std::string> pending;  // urdfdom says what, then which element
    for (const std::string& e : urdfdom_errors) {
      pending.push_back(e);
      for (const char* kind : {"Link [", "joint ["}) {
        const std::size_t at = e.find(kind);
        const std::size_t close = at == std::string::npos ? at : e.find(']', at);
        if (close == std::string::npos) continue;
        const std::string name = e.substr(at + std::strlen(kind), close - at - std::strlen(kind));
        const bool is_link = kind[0] == 'L';
        const std::string what = join(pending, "; ");
        pending.clear();
        if (is_link) {
          const bool mass_told = unread_links.count(name) != 0 && what.find("mass [") != std::string::npos;
          unread_links.insert(name);
          if (mass_told) break;
        }
        diag.error(unread_element_loc(loc, is_link, name, what), (is_link ? "hand.link." : "hand.joint.") + name,
                   "urdfdom could not read this element: " + what);
        break;
      }
    }
    if (!pending.empty()) diag.error(loc.file(), kHandPath, "urdfdom could not read the URDF: " + join(pending, "; "));
  }

  HandModel hand;
  hand.name_ = model->getName();
  hand.source_ = source_name;

  // order the tree depth first from the root, children in document order, so that each
  // joint's parent link precedes its child and a finger's joints are contiguous
  std::vector<urdf::LinkConstSharedPtr> urdf_links;
  std::vector<urdf::JointConstSharedPtr> urdf_joints;
  std::map<std::string, int> link_of_name;
  std::map<std::string, std::string> parent_joint_of;
  const auto visit = [&](const auto& self, const urdf::LinkConstSharedPtr& link) -> void {
    link_of_name[link->name] = static_cast<int>(urdf_links.size());
    urdf_links.push_back(link);
    std::vector<urdf::JointSharedPtr> children = link->child_joints;
    std::sort(children.begin(), children.end(), [&](const auto& a, const auto& b) {
      const int oa = loc.joint_order(a->name), ob = loc.joint_order(b->name);
      return oa != ob ? oa < ob : a->name < b->name;
    });
    for (const auto& j : children) {
      const urdf::LinkConstSharedPtr child = model->getLink(j->child_link_name);
      if (!child) continue;  // urdfdom checks that children exist
      if (link_of_name.count(child->name) != 0) {
        diag.error(loc.joint(j->name), "hand.joint." + j->name,
                   "link '" + child->name + "' is already the child of joint '" + parent_joint_of[child->name] +
                       "'; a hand must be a tree");
        continue;
      }
      parent_joint_of[child->name] = j->name;
      urdf_joints.push_back(j);
      self(self, child);
    }
  };
  visit(visit, model->getRoot());

  // links that the root does not reach (a loop among them)
  {
    std::vector<urdf::LinkSharedPtr> all;
    model->getLinks(all);
    std::sort(all.begin(), all.end(), [&](const auto& a, const auto& b) {
      return loc.link_order(a->name) < loc.link_order(b->name);
    });
    for (const auto& l : all)
      if (link_of_name.count(l->name) == 0)
        diag.error(loc.link(l->name), "hand.link." + l->name,
                   "link is not connected to the root link '" + model->getRoot()->name + "'; a hand must be a tree");
  }

  // joints
  std::vector<bool> moving(urdf_links.size(), false);  // a moving joint on the path from the root
  std::vector<std::string> leader_of(urdf_joints.size());  // a follower's <mimic joint="...">
  for (std::size_t k = 0; k < urdf_joints.size(); ++k) {
    const urdf::Joint& uj = *urdf_joints[k];
    const std::string path = "hand.joint." + uj.name;
    const SourceLoc at = loc.joint(uj.name);
    Joint j;
    j.name = uj.name;
    j.parent_link = link_of_name.at(uj.parent_link_name);
    j.child_link = link_of_name.at(uj.child_link_name);
    j.X_PJ = to_isometry(uj.parent_to_joint_origin_transform);
    switch (uj.type) {
      case urdf::Joint::REVOLUTE:
      case urdf::Joint::CONTINUOUS: j.type = JointType::kRevolute; break;
      case urdf::Joint::PRISMATIC: j.type = JointType::kPrismatic; break;
      case urdf::Joint::FIXED: j.type = JointType::kFixed; break;
      case urdf::Joint::FLOATING:
      case urdf::Joint::PLANAR:
      case urdf::Joint::UNKNOWN:
        diag.error(at, path,
                   std::string("joint type '") + (uj.type == urdf::Joint::FLOATING ? "floating"
                                                  : uj.type == urdf::Joint::PLANAR ? "planar"
                                                                                   : "unknown") +
                       "' is not supported; use revolute, continuous, prismatic or fixed");
        break;
    }
    if (uj.mimic && uj.type == urdf::Joint::FIXED) {
      diag.error(loc.inner(loc.index().joint(uj.name), "mimic"), path + ".mimic",
                 "a fixed joint cannot mimic another; make it revolute, continuous or prismatic, or remove the "
                 "<mimic>");
    } else if (uj.mimic) {
      leader_of[k] = uj.mimic->joint_name;
      j.mimic_multiplier = uj.mimic->multiplier;
      j.mimic_offset = uj.mimic->offset;
    }
    if (j.type != JointType::kFixed) {
      const Eigen::Vector3d axis(uj.axis.x, uj.axis.y, uj.axis.z);
      if (!(axis.norm() > 1e-12))
        diag.error(loc.inner(loc.index().joint(uj.name), "axis"), path + ".axis", "axis has zero length");
      else j.axis_J = axis.normalized();
      if (uj.type == urdf::Joint::CONTINUOUS) {
        j.lower = -std::numeric_limits<double>::infinity();
        j.upper = std::numeric_limits<double>::infinity();
      } else if (uj.limits) {
        j.lower = uj.limits->lower;
        j.upper = uj.limits->upper;
        if (j.lower > j.upper)
          diag.error(loc.inner(loc.index().joint(uj.name), "limit"), path + ".limit",
                     "lower limit " + fmt(j.lower) + " is above upper limit " + fmt(j.upper));
        else if (j.lower == j.upper)
          diag.error(loc.inner(loc.index().joint(uj.name), "limit"), path + ".limit",
                     "lower and upper limits are both " + fmt(j.lower) +
                         ", so the joint could not move (a missing `lower` or `upper` reads as 0); give its "
                         "range, or make it type=\"fixed\"");
      }
      const auto given = options.joint_limits.find(uj.name);
      if (given != options.joint_limits.end()) {  // the scene's range replaces the URDF's
        j.lower = given->second.first;
        j.upper = given->second.second;
      }
      if (uj.limits) {
        j.effort_limit = uj.limits->effort;
        j.velocity_limit = uj.limits->velocity;
        if (j.effort_limit < 0.0 || j.velocity_limit < 0.0)
          diag.error(loc.inner(loc.index().joint(uj.name), "limit"), path + ".limit",
                     "effort and velocity limits must be >= 0");
      }
      if (uj.dynamics) j.damping = uj.dynamics->damping;
      if (leader_of[k].empty()) {
        j.dof = hand.dof_++;
        hand.dof_joints_.push_back(static_cast<int>(k));
      }
    }
    moving[static_cast<std::size_t>(j.child_link)] =
        moving[static_cast<std::size_t>(j.parent_link)] || j.type != JointType::kFixed;
    hand.joints_.push_back(j);
  }

  // the scene's joint limits name moving joints of this hand
  for (const auto& entry : options.joint_limits) {
    const int k = hand.joint_index(entry.first);
    const auto at = options.joint_limit_locs.find(entry.first);
    const SourceLoc where = at != options.joint_limit_locs.end() ? at->second : loc.file();
    if (k < 0) {
      std::vector<std::string> names;
      for (const Joint& j : hand.joints_) names.push_back(j.name);
      diag.error(where, "hand.joint_limits." + entry.first,
                 "hand '" + hand.name_ + "' has no joint `" + entry.first + "`" + did_you_mean(entry.first, names));
    } else if (hand.joints_[static_cast<std::size_t>(k)].type == JointType::kFixed) {
      diag.error(where, "hand.joint_limits." + entry.first, "joint `" + entry.first + "` is fixed and has no range");
    }
  }

  // followers take their leader's dof: an actuated joint of this hand
  for (std::size_t k = 0; k < hand.joints_.size(); ++k) {
    if (leader_of[k].empty()) continue;
    Joint& j = hand.joints_[k];
    const std::string& leader = leader_of[k];
    const SourceLoc at = loc.inner(loc.index().joint(j.name), "mimic");
    const std::string path = "hand.joint." + j.name + ".mimic";
    const int l = hand.joint_index(leader);
    if (leader == j.name) {
      diag.error(at, path, "joint '" + j.name + "' mimics itself; name the joint whose actuator drives it");
    } else if (l < 0) {
      diag.error(at, path, "mimics joint '" + leader + "', which is not a joint of hand '" + hand.name_ + "'");
    } else if (urdf_joints[static_cast<std::size_t>(l)]->type == urdf::Joint::FIXED) {
      diag.error(at, path, "mimics joint '" + leader +
                               "', which is fixed; a leader is a revolute, continuous or prismatic joint");
    } else if (!leader_of[static_cast<std::size_t>(l)].empty()) {
      // q = m (m_l q_k + o_l) + o
      const Joint& lj = hand.joints_[static_cast<std::size_t>(l)];
      diag.error(at, path,
                 "mimics joint '" + leader + "', which itself mimics '" + leader_of[static_cast<std::size_t>(l)] +
                     "'; chains of mimics are not resolved: mimic '" + leader_of[static_cast<std::size_t>(l)] +
                     "' directly, with multiplier=\"" + fmt(j.mimic_multiplier * lj.mimic_multiplier) +
                     "\" offset=\"" + fmt(j.mimic_multiplier * lj.mimic_offset + j.mimic_offset) + "\"");
    } else if (hand.joints_[static_cast<std::size_t>(l)].dof >= 0 && j.type != JointType::kFixed) {
      const Joint& lj = hand.joints_[static_cast<std::size_t>(l)];
      j.mimic_of = l;
      j.dof = lj.dof;
      // where the leader's range takes the follower, against the follower's own limits
      const double a = j.mimic_multiplier == 0.0 ? j.mimic_offset : j.mimic_multiplier * lj.lower + j.mimic_offset;
      const double b = j.mimic_multiplier == 0.0 ? j.mimic_offset : j.mimic_multiplier * lj.upper + j.mimic_offset;
      const double lo = std::min(a, b), hi = std::max(a, b), slack = 1e-9 * (1.0 + std::abs(lo) + std::abs(hi));
      if (options.warnings != nullptr && (lo < j.lower - slack || hi > j.upper + slack))
        options.warnings->warning(at, path,
                                  "over its leader's range [" + fmt(lj.lower) + ", " + fmt(lj.upper) +
                                      "] the joint would move over [" + fmt(lo) + ", " + fmt(hi) +
                                      "], outside its own limits [" + fmt(j.lower) + ", " + fmt(j.upper) +
                                      "]: the simulator stops it, and its leader with it, at those limits");
    }  // else a joint type refused above
  }

  // collision meshes: their files relative to the URDF's folder, or on the package path
  const std::string urdf_dir = std::filesystem::path(source_name).parent_path().string();
  const std::vector<std::string> package_path = detail::mesh_package_path(options.package_path);
  for (const auto& entry : options.collision) {
    const std::string& name = entry.first;
    if (link_of_name.count(name) != 0) continue;
    std::vector<std::string> names;
    for (const auto& ul : urdf_links) names.push_back(ul->name);
    const auto at = options.collision_locs.find(name);
    std::string msg = "hand '" + hand.name_ + "' has no link `" + name + "`";
    const std::string hint = did_you_mean(name, names);
    if (!hint.empty()) msg += hint;
    else msg += "; its links nearest that name: " + join(nearest(name, names), ", ");
    diag.error(at != options.collision_locs.end() ? at->second : loc.file(), "hand.collision." + name, msg);
  }

  // links
  std::vector<std::size_t> massless;  // moving links without <inertial> or with mass 0
  detail::MeshCache meshes;           // each mesh file read and hulled once
  for (std::size_t i = 0; i < urdf_links.size(); ++i) {
    const urdf::Link& ul = *urdf_links[i];
    const std::string path = "hand.link." + ul.name;
    Link l;
    l.name = ul.name;
    l.parent_joint = i == 0 ? -1 : static_cast<int>(i) - 1;
    if (ul.inertial) {
      const urdf::Inertial& in = *ul.inertial;
      l.inertial.mass_kg = in.mass;
      l.inertial.X_LC = to_isometry(in.origin);
      l.inertial.inertia_C << in.ixx, in.ixy, in.ixz, in.ixy, in.iyy, in.iyz, in.ixz, in.iyz, in.izz;
    }
    // a moving link without a mass gets one from its collision geometry (below)
    if (moving[i] && (!ul.inertial || l.inertial.mass_kg == 0.0) && unread_links.count(ul.name) == 0)
      massless.push_back(i);
    else if (moving[i] && !(l.inertial.mass_kg > 0.0) && unread_links.count(ul.name) == 0)
      diag.error(loc.inner(loc.index().link(ul.name), "inertial/mass"), path + ".inertial",
                 "a moving link needs a mass > 0 kg, got " + fmt(l.inertial.mass_kg));
    const auto replaced = options.collision.find(ul.name);
    if (replaced != options.collision.end()) l.collisions = replaced->second;
    std::size_t k = 0;  // the collision's place among the link's collision geometries in the text
    for (const auto& uc : ul.collision_array) {
      if (replaced != options.collision.end()) break;
      if (!uc || !uc->geometry) continue;
      const std::size_t nth = k++;
      Shape s;
      s.X_LS = to_isometry(uc->origin);
      const urdf::Geometry& g = *uc->geometry;
      switch (g.type) {
        case urdf::Geometry::BOX: {
          const auto& b = static_cast<const urdf::Box&>(g);
          s.type = Shape::Type::kBox;
          s.size = Eigen::Vector3d(b.dim.x, b.dim.y, b.dim.z);
          break;
        }
        case urdf::Geometry::CYLINDER: {
          const auto& c = static_cast<const urdf::Cylinder&>(g);
          s.type = Shape::Type::kCylinder;
          s.size = Eigen::Vector3d(c.radius, c.length, 0.0);
          break;
        }
        case urdf::Geometry::SPHERE: {
          s.type = Shape::Type::kSphere;
          s.size = Eigen::Vector3d(static_cast<const urdf::Sphere&>(g).radius, 0.0, 0.0);
          break;
        }
        case urdf::Geometry::MESH: {
          const auto& m = static_cast<const urdf::Mesh&>(g);
          s.type = Shape::Type::kMesh;
          s.size = Eigen::Vector3d(m.scale.x, m.scale.y, m.scale.z);
          detail::MeshOptions mo;
          mo.urdf_dir = urdf_dir;
          mo.package_path = package_path;
          mo.scale = s.size;
          mo.max_hull_vertices = options.max_hull_vertices;
          mo.per_part = options.mesh_per_part;
          const detail::MeshLoad& loaded = meshes.load(m.filename, mo);
          if (loaded.hulls.empty()) {
            diag.error(collision_loc(loc, ul.name, nth), path + ".collision", loaded.error);
            continue;
          }
          for (std::size_t p = 0; p < loaded.hulls.size(); ++p) {
            s.mesh = loaded.hulls[p];
            const std::string part =
                loaded.hulls.size() > 1 ? " (part " + std::to_string(p + 1) + ")" : std::string();
            if (s.mesh->capped() && options.warnings != nullptr)
              options.warnings->warning(
                  collision_loc(loc, ul.name, nth), path + ".collision",
                  "the convex hull of mesh \"" + m.filename + "\"" + part + " has " +
                      std::to_string(s.mesh->hull_vertices) + " vertices (of " +
                      std::to_string(s.mesh->source_vertices) + " in the file), more than " +
                      "hand.mesh.max_hull_vertices = " + std::to_string(options.max_hull_vertices) + "; kept " +
                      std::to_string(s.mesh->vertices.size()) + " of them, spread out");
            l.collisions.push_back(s);
          }
          continue;
        }
      }
      const int n = s.type == Shape::Type::kBox ? 3 : s.type == Shape::Type::kCylinder ? 2 : 1;
      bool ignored = false;  // a zero-size marker on a link fixed to its parent
      for (int d = 0; d < n; ++d) {
        const double v = s.size[d];
        if (v > 0.0 && v <= kMaxShapeSize_m) continue;
        const char* tag = s.type == Shape::Type::kBox ? "box" : s.type == Shape::Type::kCylinder ? "cylinder" : "sphere";
        const char* what = s.type == Shape::Type::kBox ? "side" : d == 0 ? "radius" : "length";
        if (v == 0.0 && (i == 0 || hand.joints_[i - 1].type == JointType::kFixed)) {
          ignored = true;
          if (options.warnings)
            options.warnings->warning(collision_loc(loc, ul.name, nth), path + ".collision",
                                      std::string("collision ") + tag + " " + what +
                                          " 0 m on a link fixed to its parent (a marker?) is ignored");
          break;
        }
        diag.error(collision_loc(loc, ul.name, nth), path + ".collision",
                   std::string("collision ") + tag + " " + what + " " + fmt(v) +
                       " m is out of range; expected a size in (0, " + fmt(kMaxShapeSize_m) + "] m");
        break;
      }
      if (!ignored) l.collisions.push_back(s);
    }
    hand.links_.push_back(l);
  }

  // rigid bodies: a link joined to its parent by a fixed joint moves with it
  for (std::size_t i = 0; i < hand.links_.size(); ++i) {
    Link& l = hand.links_[i];
    if (l.parent_joint < 0) {
      l.body = static_cast<int>(i);
      continue;
    }
    const Joint& j = hand.joints_[static_cast<std::size_t>(l.parent_joint)];
    l.body = j.type == JointType::kFixed ? hand.links_[static_cast<std::size_t>(j.parent_link)].body : static_cast<int>(i);
  }

  // moving links without a mass: a uniform density over their collision shapes
  if (!massless.empty()) {
    std::vector<std::string> measured, guessed;
    for (const std::size_t i : massless) {
      Link& l = hand.links_[i];
      if (assumed_inertial(l, options.default_density_kg_m3, l.inertial)) measured.push_back(l.name + " (" + grams(l.inertial.mass_kg) + ")");
      else guessed.push_back(l.name);
    }
    std::ostringstream os;
    os << massless.size() << (massless.size() == 1 ? " moving link has" : " moving links have")
       << " no <inertial> (or a mass of 0)";
    if (!measured.empty())
      os << "; assumed a density of " << fmt(options.default_density_kg_m3)
         << " kg/m^3 (hand.default_density) over the collision geometry of " << join(measured, ", ");
    if (!guessed.empty())
      os << "; without collision geometry, assumed " << grams(kDefaultMass_kg) << " in a sphere of "
         << fmt(kDefaultRadius_m * 1e3) << " mm radius at the link origin: " << join(guessed, ", ");
    os << "; give each an <inertial> for its real mass";
    if (options.warnings) {
      const std::string& first = hand.links_[massless.front()].name;
      options.warnings->warning(loc.link(first), "hand.link." + first + ".inertial", os.str());
    }
  }

  // moving joints without a torque limit
  {
    std::vector<std::string> unlimited;
    for (const Joint& j : hand.joints_)
      if (j.dof >= 0 && j.effort_limit == 0.0) unlimited.push_back(j.name);
    if (!unlimited.empty() && options.warnings) {
      const std::string& first = unlimited.front();
      options.warnings->warning(
          loc.inner(loc.index().joint(first), "limit"), "hand.joint." + first + ".limit",
          std::to_string(unlimited.size()) + (unlimited.size() == 1 ? " joint has" : " joints have") +
              " an effort limit of 0 (effort=\"0\" or no <limit>), read as no torque limit: " + join(unlimited, ", "));
    }
  }

  // the palm: its link and every link rigidly fixed to it
  int palm = 0;
  if (!options.palm_link.empty()) {
    palm = hand.link_index(options.palm_link);
    if (palm < 0) {
      diag.error(loc.file(), "hand.palm_link",
                 "unknown link '" + options.palm_link + "'" + did_you_mean(options.palm_link, link_names_of(hand)));
      palm = 0;
    }
  }
  const int palm_body = hand.links_[static_cast<std::size_t>(palm)].body;
  const auto in_palm = [&](int l) { return hand.links_[static_cast<std::size_t>(l)].body == palm_body; };
  // the chain from the palm to `tip` (false when the palm is not on the tip's path to the root)
  const auto chain = [&](Finger& f) {
    for (int l = f.tip_link; !in_palm(l);) {
      if (l == 0) return false;
      const Joint& j = hand.joints_[static_cast<std::size_t>(hand.links_[static_cast<std::size_t>(l)].parent_joint)];
      f.links.push_back(l);
      if (j.dof >= 0) f.dofs.push_back(j.dof);
      l = j.parent_link;
    }
    std::reverse(f.links.begin(), f.links.end());
    std::reverse(f.dofs.begin(), f.dofs.end());
    drop_repeats(f.dofs);  // followers move with their leader's dof
    return true;
  };
  // contact point: first sphere, else first shape, else the link origin
  const auto default_tip_point = [&](Finger& f) {
    const auto& shapes = hand.links_[static_cast<std::size_t>(f.tip_link)].collisions;
    const auto sphere = std::find_if(shapes.begin(), shapes.end(),
                                     [](const Shape& s) { return s.type == Shape::Type::kSphere; });
    if (sphere != shapes.end()) f.p_tip_L = sphere->X_LS.translation();
    else if (!shapes.empty()) f.p_tip_L = shapes.front().X_LS.translation();
  };

  if (hints.empty()) {
    // fingers: palm to every leaf link below it with a moving joint on its path, in link order
    std::vector<bool> has_child(hand.links_.size(), false);
    for (const Joint& j : hand.joints_) has_child[static_cast<std::size_t>(j.parent_link)] = true;
    for (std::size_t i = 1; i < hand.links_.size(); ++i) {
      if (has_child[i] || !moving[i] || in_palm(static_cast<int>(i))) continue;
      Finger f;
      f.tip_link = static_cast<int>(i);
      if (!chain(f) || f.dofs.empty()) continue;
      default_tip_point(f);
      f.name = default_finger_name(hand.links_[i].name);
      hand.fingers_.push_back(f);
    }
  } else {
    // declared fingers, and only those
    std::set<std::string> names;
    std::map<int, std::string> finger_of_link;
    for (const FingerHint& h : hints) {
      const std::string path = "hand.fingers." + h.name;
      const SourceLoc at = h.loc.file.empty() ? loc.file() : h.loc;
      if (!names.insert(h.name).second) {
        diag.error(at, path, "finger '" + h.name + "' is declared more than once");
        continue;
      }
      Finger f;
      f.name = h.name;
      f.tip_link = hand.link_index(h.tip_link);
      if (f.tip_link < 0) {
        diag.error(at, path + ".tip_link", "tip link '" + h.tip_link + "' is not a link of hand '" + hand.name_ + "'" +
                                               did_you_mean(h.tip_link, link_names_of(hand)));
        continue;
      }
      const std::string palm_name = hand.links_[static_cast<std::size_t>(palm)].name;
      if (in_palm(f.tip_link)) {
        diag.error(at, path + ".tip_link", "link '" + h.tip_link + "' is part of the palm ('" + palm_name +
                                               "' and the links fixed to it); a fingertip moves");
        continue;
      }
      if (!chain(f)) {
        diag.error(at, path + ".tip_link",
                   "link '" + h.tip_link + "' is not reachable from the palm link '" + palm_name + "'");
        continue;
      }
      if (!h.links.empty()) {
        // the declared links, the tip last, others in link order
        std::vector<int> links;
        bool ok = true;
        for (const std::string& name : h.links) {
          const int l = hand.link_index(name);
          if (l < 0) {
            diag.error(at, path + ".links", "unknown link '" + name + "'" + did_you_mean(name, link_names_of(hand)));
            ok = false;
          } else if (in_palm(l)) {
            diag.error(at, path + ".links", "link '" + name + "' is part of the palm, not of a finger");
            ok = false;
          } else if (std::find(links.begin(), links.end(), l) != links.end()) {
            diag.error(at, path + ".links", "link '" + name + "' is listed twice");
            ok = false;
          } else if (l != f.tip_link) {
            links.push_back(l);
          }
        }
        if (!ok) continue;
        std::sort(links.begin(), links.end());
        links.push_back(f.tip_link);
        f.links = links;
      }
      bool shared = false;
      for (const int l : f.links) {
        const auto [it, fresh] = finger_of_link.emplace(l, f.name);
        if (fresh) continue;
        diag.error(at, path + (h.links.empty() ? ".tip_link" : ".links"),
                   "link '" + hand.links_[static_cast<std::size_t>(l)].name + "' is already a link of finger '" +
                       it->second + "'");
        shared = true;
        break;
      }
      if (shared) continue;
      if (h.tip_point_L) f.p_tip_L = *h.tip_point_L;
      else default_tip_point(f);
      if (h.pad_normal_L) {
        if (!(h.pad_normal_L->norm() > 1e-9) || !h.pad_normal_L->allFinite()) {
          diag.error(at, path + ".pad_normal", "expected a non-zero direction [x, y, z], got [" +
                                                  fmt(h.pad_normal_L->x()) + ", " + fmt(h.pad_normal_L->y()) + ", " +
                                                  fmt(h.pad_normal_L->z()) + "]");
          continue;
        }
        f.pad_normal_L = h.pad_normal_L->normalized();
      }
      hand.fingers_.push_back(f);
      hand.pad_declared_.resize(hand.fingers_.size(), 0);
      hand.pad_declared_.back() = h.pad_normal_L ? 1 : 0;
    }
  }
  std::set<std::string> finger_names;
  for (const Finger& f : hand.fingers_)
    if (!finger_names.insert(f.name).second)
      diag.error(loc.file(), "hand.fingers." + f.name,
                 "two fingers are named '" + f.name + "'; name them in the scene's hand.fingers");

  // pads not declared face where the contact point moves when the last joint flexes (q = 0)
  if (!diag.has_errors() && hand.dof_ > 0) {
    std::vector<Eigen::Isometry3d> X_BL;
    hand.forward_kinematics(Eigen::VectorXd::Zero(hand.dof_), X_BL);
    Eigen::Matrix<double, 3, Eigen::Dynamic> J;
    for (std::size_t k = 0; k < hand.fingers_.size(); ++k) {
      Finger& f = hand.fingers_[k];
      if (k < hand.pad_declared_.size() && hand.pad_declared_[k]) continue;
      hand.point_jacobian(X_BL, f.tip_link, f.p_tip_L, J);
      const Eigen::Vector3d axis =
          X_BL[static_cast<std::size_t>(f.tip_link)].linear().transpose() * J.col(f.dofs.back());
      f.pad_normal_L = axis.norm() < 1e-12 ? Eigen::Vector3d(-Eigen::Vector3d::UnitZ()) : Eigen::Vector3d(axis.normalized());
    }
  }

  if (hand.dof_ == 0 && !diag.has_errors())
    diag.error(loc.file(), kHandPath, "the hand has no moving joints");
  if (diag.has_errors()) throw LoadError(in_file_order(diag));
  return hand;
}

// --- lookups ---

std::vector<std::string> HandModel::dof_names() const {
  std::vector<std::string> out;
  out.reserve(dof_joints_.size());
  for (const int j : dof_joints_) out.push_back(joints_[static_cast<std::size_t>(j)].name);
  return out;
}

int HandModel::link_index(const std::string& name) const {
  for (std::size_t i = 0; i < links_.size(); ++i)
    if (links_[i].name == name) return static_cast<int>(i);
  return -1;
}

int HandModel::joint_index(const std::string& name) const {
  for (std::size_t i = 0; i < joints_.size(); ++i)
    if (joints_[i].name == name) return static_cast<int>(i);
  return -1;
}

int HandModel::finger_index(const std::string& name) const {
  for (std::size_t i = 0; i < fingers_.size(); ++i)
    if (fingers_[i].name == name) return static_cast<int>(i);
  return -1;
}

int HandModel::dof_index(const std::string& joint_name) const {
  const int j = joint_index(joint_name);
  return j < 0 || joints_[static_cast<std::size_t>(j)].is_follower() ? -1 : joints_[static_cast<std::size_t>(j)].dof;
}

std::string HandModel::hash() const {
  // canonical text: one line per link, joint and finger, in model order
  std::ostringstream os;
  os << "dexphase-hand-model 1\n";
  for (const Link& l : links_) {
    os << "link " << l.name << " parent_joint " << l.parent_joint << " mass " << canon(l.inertial.mass_kg) << " com";
    canon_pose(os, l.inertial.X_LC);
    os << " inertia";
    for (int r = 0; r < 3; ++r)
      for (int c = r; c < 3; ++c) os << ' ' << canon(l.inertial.inertia_C(r, c));
    os << '\n';
  }
  for (const Joint& j : joints_) {
    os << "joint " << j.name << ' ' << type_name(j.type) << " parent " << j.parent_link << " child " << j.child_link
       << " origin";
    canon_pose(os, j.X_PJ);
    os << " axis";
    canon_vec(os, j.axis_J);
    os << " limits " << canon(j.lower) << ' ' << canon(j.upper) << " effort " << canon(j.effort_limit) << " velocity "
       << canon(j.velocity_limit) << " damping " << canon(j.damping) << " dof " << j.dof;
    // only followers: a hand without mimics keeps its hash
    if (j.is_follower())
      os << " mimic " << j.mimic_of << ' ' << canon(j.mimic_multiplier) << ' ' << canon(j.mimic_offset);
    os << '\n';
  }
  for (std::size_t k = 0; k < fingers_.size(); ++k) {
    const Finger& f = fingers_[k];
    os << "finger " << f.name << " tip " << f.tip_link << " dofs";
    for (const int d : f.dofs) os << ' ' << d;
    os << " links";
    for (const int l : f.links) os << ' ' << l;
    os << " p_tip";
    canon_vec(os, f.p_tip_L);
    // declared pads; a derived normal follows from what is hashed already
    if (k < pad_declared_.size() && pad_declared_[k]) {
      os << " pad_normal";
      canon_vec(os, f.pad_normal_L);
    }
    os << '\n';
  }
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(fnv1a64(os.str())));
  return buf;
}

// --- kinematics: fixed-size Eigen types only, no allocation once outputs are sized ---

void HandModel::forward_kinematics(const Eigen::VectorXd& q, std::vector<Eigen::Isometry3d>& X_BL) const {
  assert(q.size() == dof_);
  if (X_BL.size() != links_.size()) X_BL.resize(links_.size());
  X_BL[0].setIdentity();
  for (const Joint& j : joints_) {
    Eigen::Isometry3d& X = X_BL[static_cast<std::size_t>(j.child_link)];
    X = X_BL[static_cast<std::size_t>(j.parent_link)] * j.X_PJ;
    if (j.type == JointType::kRevolute) X.rotate(Eigen::AngleAxisd(j.position(q), j.axis_J));
    else if (j.type == JointType::kPrismatic) X.translate(j.position(q) * j.axis_J);
  }
}

void HandModel::point_jacobian(const std::vector<Eigen::Isometry3d>& X_BL, int link, const Eigen::Vector3d& p_L,
                               Eigen::Matrix<double, 3, Eigen::Dynamic>& J_B) const {
  assert(X_BL.size() == links_.size() && link >= 0 && link < static_cast<int>(links_.size()));
  J_B.resize(3, dof_);
  J_B.setZero();
  const Eigen::Vector3d p_B = X_BL[static_cast<std::size_t>(link)] * p_L;
  // walk from the link to the root; a joint's frame moves with its child link. A follower
  // moves at multiplier times its leader's rate: several joints may add to one column
  for (int l = link; l > 0;) {
    const Joint& j = joints_[static_cast<std::size_t>(links_[static_cast<std::size_t>(l)].parent_joint)];
    if (j.dof >= 0) {
      const Eigen::Isometry3d& X_BJ = X_BL[static_cast<std::size_t>(j.child_link)];
      const Eigen::Vector3d a_B = X_BJ.linear() * j.axis_J;
      if (j.type == JointType::kRevolute) J_B.col(j.dof) += j.mimic_multiplier * a_B.cross(p_B - X_BJ.translation());
      else J_B.col(j.dof) += j.mimic_multiplier * a_B;
    }
    l = j.parent_link;
  }
}

void HandModel::gravity_torques(const std::vector<Eigen::Isometry3d>& X_BL, const Eigen::Vector3d& g_B,
                                Eigen::VectorXd& tau) const {
  assert(X_BL.size() == links_.size());
  tau.resize(dof_);
  tau.setZero();
  // tau_hold = -sum_links J_com^T (m g): the torque that cancels gravity's generalized force
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const Inertial& in = links_[i].inertial;
    if (in.mass_kg == 0.0) continue;
    const Eigen::Vector3d p_B = X_BL[i] * in.X_LC.translation();
    const Eigen::Vector3d f_B = in.mass_kg * g_B;
    for (int l = static_cast<int>(i); l > 0;) {
      const Joint& j = joints_[static_cast<std::size_t>(links_[static_cast<std::size_t>(l)].parent_joint)];
      if (j.dof >= 0) {
        const Eigen::Isometry3d& X_BJ = X_BL[static_cast<std::size_t>(j.child_link)];
        const Eigen::Vector3d a_B = X_BJ.linear() * j.axis_J;
        const Eigen::Vector3d col =
            j.type == JointType::kRevolute ? Eigen::Vector3d(a_B.cross(p_B - X_BJ.translation())) : a_B;
        tau[j.dof] -= j.mimic_multiplier * col.dot(f_B);
      }
      l = j.parent_link;
    }
  }
}

void HandModel::mass_matrix(const std::vector<Eigen::Isometry3d>& X_BL, Eigen::MatrixXd& M) const {
  assert(X_BL.size() == links_.size());
  M.resize(dof_, dof_);
  M.setZero();
  // the columns of joint j for a point p: angular a_B and linear a_B x (p - o_J) (revolute)
  // or 0 and a_B (prismatic), times the follower's multiplier
  const auto columns = [&](const Joint& j, const Eigen::Vector3d& p_B, Eigen::Vector3d& w, Eigen::Vector3d& v) {
    const Eigen::Isometry3d& X_BJ = X_BL[static_cast<std::size_t>(j.child_link)];
    const Eigen::Vector3d a_B = X_BJ.linear() * j.axis_J;
    if (j.type == JointType::kRevolute) {
      w = j.mimic_multiplier * a_B;
      v = j.mimic_multiplier * a_B.cross(p_B - X_BJ.translation());
    } else {
      w.setZero();
      v = j.mimic_multiplier * a_B;
    }
  };
  for (std::size_t i = 0; i < links_.size(); ++i) {
    const Inertial& in = links_[i].inertial;
    if (in.mass_kg == 0.0 && in.inertia_C.isZero()) continue;
    const Eigen::Vector3d p_B = X_BL[i] * in.X_LC.translation();
    const Eigen::Matrix3d R = X_BL[i].linear() * in.X_LC.linear();
    const Eigen::Matrix3d I_B = R * in.inertia_C * R.transpose();
    // every pair of moving joints on the link's path to the root
    for (int l1 = static_cast<int>(i); l1 > 0;) {
      const Joint& j1 = joints_[static_cast<std::size_t>(links_[static_cast<std::size_t>(l1)].parent_joint)];
      l1 = j1.parent_link;
      if (j1.dof < 0) continue;
      Eigen::Vector3d w1, v1;
      columns(j1, p_B, w1, v1);
      const Eigen::Vector3d Iw1 = I_B * w1;
      for (int l2 = static_cast<int>(i); l2 > 0;) {
        const Joint& j2 = joints_[static_cast<std::size_t>(links_[static_cast<std::size_t>(l2)].parent_joint)];
        l2 = j2.parent_link;
        if (j2.dof < 0) continue;
        Eigen::Vector3d w2, v2;
        columns(j2, p_B, w2, v2);
        M(j1.dof, j2.dof) += in.mass_kg * v1.dot(v2) + Iw1.dot(w2);
      }
    }
  }
}

}  // namespace dexphase::control
