#include "lab/suite_spec.hpp"

#include <fnmatch.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>

#include "cli_checks.hpp"
#include "dexphase/control/spec/text_file.hpp"
#include "dexphase/control/spec/yaml_reader.hpp"

namespace dexphase::apps {
namespace {

namespace fs = std::filesystem;
using control::Diagnostics;
using control::YamlReader;

// The most points a sweep expands to (grid or random), and cases a suite expands to.
constexpr std::uint64_t kMaxSweepPoints = 10000;
constexpr std::size_t kMaxSuiteCases = 100000;

// `a * b`, or nullopt when it does not fit in 64 bits
std::optional<std::uint64_t> times(std::uint64_t a, std::uint64_t b) {
  std::uint64_t p = 0;
  if (__builtin_mul_overflow(a, b, &p)) return std::nullopt;
  return p;
}

// a YAML value as one line of flow YAML, as `--set` takes it
std::string flow(const YAML::Node& n) {
  if (n.IsScalar()) return n.Scalar();
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

// YAML merge keys (`<<: *anchor`, or a list of anchors), which yaml-cpp 0.7 reads as a
// plain key: the merged maps' keys are added where the map does not have them (in place,
// so that every other key keeps its source location)
void resolve_merges(YAML::Node node, int depth = 0) {
  if (depth > 64) return;
  if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) resolve_merges(node[i], depth + 1);
    return;
  }
  if (!node.IsMap()) return;
  const YAML::Node merge = node["<<"];
  if (merge.IsDefined()) {
    std::vector<YAML::Node> sources;
    if (merge.IsMap()) sources.push_back(merge);
    if (merge.IsSequence())
      for (std::size_t i = 0; i < merge.size(); ++i) sources.push_back(merge[i]);
    node.remove("<<");
    for (YAML::Node src : sources) {
      resolve_merges(src, depth + 1);
      if (!src.IsMap()) continue;
      for (auto it = src.begin(); it != src.end(); ++it)
        if (!node[it->first.Scalar()].IsDefined()) node[it->first.Scalar()] = it->second;
    }
  }
  for (auto it = node.begin(); it != node.end(); ++it) resolve_merges(it->second, depth + 1);
}

std::string where(const YAML::Node& n, const std::string& file) { return control::loc_of(n, file).str(); }

// `key` of `a` replaced by `b`'s, keys of both maps merged one level down for `deep`
YAML::Node merge(const YAML::Node& a, const YAML::Node& b, const std::set<std::string>& deep) {
  if (!a.IsDefined() || !a.IsMap()) return b;
  if (!b.IsDefined() || !b.IsMap()) return a;
  YAML::Node out(YAML::NodeType::Map);
  for (auto it = a.begin(); it != a.end(); ++it) out[it->first.Scalar()] = it->second;
  for (auto it = b.begin(); it != b.end(); ++it) {
    const std::string k = it->first.Scalar();
    if (deep.count(k) && out[k].IsMap() && it->second.IsMap()) {
      YAML::Node m(YAML::NodeType::Map);
      for (auto i = out[k].begin(); i != out[k].end(); ++i) m[i->first.Scalar()] = i->second;
      for (auto i = it->second.begin(); i != it->second.end(); ++i) m[i->first.Scalar()] = i->second;
      out[k] = m;
    } else {
      out[k] = it->second;
    }
  }
  return out;
}

Bound read_bound(YamlReader& r) {
  Bound b;
  b.min = r.optional_number("min");
  b.max = r.optional_number("max");
  if (b.empty()) r.error("", "give `min`, `max` or both");
  return b;
}

// a list item that is a name or a map with `key`
template <class F>
void each_item(YamlReader& r, const std::string& key, const std::string& file, F&& f) {
  const YAML::Node list = r.child(key);
  if (!list.IsDefined() || list.IsNull()) return;
  if (!list.IsSequence()) {
    r.error(key, "expected a list");
    return;
  }
  for (std::size_t i = 0; i < list.size(); ++i) f(list[i], r.child_path(key) + "." + std::to_string(i), file);
}

Expectations read_expect(const YAML::Node& node, const std::string& path, const std::string& file, Diagnostics& d) {
  Expectations e;
  if (!node.IsDefined() || node.IsNull()) return e;
  e.where = where(node, file);
  YamlReader r(node, path, file, d);
  if (!r.valid()) return e;
  e.outcome = r.has("outcome") ? r.choice("outcome", {"success", "failure", "aborted"}, "") : "";
  e.task_outcome = r.string("task_outcome");
  e.entered = r.strings("entered");
  e.never_entered = r.strings("never_entered");
  e.never_commits = r.strings("never_commits");
  if (r.has("max_transitions")) e.max_transitions = r.integer("max_transitions", 0, control::Range::at_least(0));

  each_item(r, "commits", file, [&](const YAML::Node& n, const std::string& p, const std::string& f) {
    CommitExpect c;
    c.where = where(n, f);
    if (n.IsScalar()) {
      c.event = n.Scalar();
    } else {
      YamlReader ri(n, p, f, d);
      c.event = ri.required_string("event");
      c.from = ri.string("from");
      c.to = ri.string("to");
      c.within_s = ri.optional_number("within_s", control::Range::at_least(0.0));
      c.after_s = ri.number("after_s", 0.0, control::Range::at_least(0.0));
      ri.finish();
    }
    e.commits.push_back(c);
  });
  for (const char* key : {"violated", "never_violated"}) {
    const bool never = std::string(key) == "never_violated";
    each_item(r, key, file, [&](const YAML::Node& n, const std::string& p, const std::string& f) {
      ViolationExpect v;
      v.where = where(n, f);
      if (n.IsScalar()) {
        v.constraint = n.Scalar();
      } else {
        YamlReader ri(n, p, f, d);
        v.constraint = ri.required_string("constraint");
        v.kind = ri.has("kind") ? ri.choice("kind", {"soft", "hard"}, "") : "";
        v.phase = ri.string("phase");
        if (!never) {
          v.limit = ri.optional_number("limit");
          v.within_s = ri.optional_number("within_s", control::Range::at_least(0.0));
        }
        ri.finish();
      }
      (never ? e.never_violated : e.violated).push_back(v);
    });
  }

  // signals: {COLUMN: {max|min|abs_max|reaches|final_min|final_max|mean_min|mean_max: v, from_s, to_s}}
  const YAML::Node signals = r.child("signals");
  if (signals.IsDefined() && !signals.IsNull()) {
    if (!signals.IsMap()) {
      r.error("signals", "expected a map: column -> {max: v, min: v, abs_max: v, final_min: v, final_max: v}");
    } else {
      for (auto it = signals.begin(); it != signals.end(); ++it) {
        const std::string column = it->first.Scalar();
        YamlReader ri(it->second, r.child_path("signals") + "." + column, file, d);
        if (!ri.valid()) continue;
        const double from = ri.number("from_s", 0.0, control::Range::at_least(0.0));
        const std::optional<double> to = ri.optional_number("to_s", control::Range::at_least(0.0));
        bool any = false;
        for (const char* stat : {"max", "min", "abs_max", "reaches", "final_min", "final_max", "mean_min", "mean_max"}) {
          const std::optional<double> v = ri.optional_number(stat);
          if (!v) continue;
          any = true;
          SignalExpect s;
          s.column = column;
          s.from_s = from;
          s.to_s = to;
          s.where = where(it->second[stat], file);
          const std::string st = stat;
          if (st == "max" || st == "abs_max") {
            s.stat = st;
            s.bound.max = v;
          } else if (st == "min" || st == "reaches") {
            s.stat = st;  // reaches: max(x) >= v
            s.bound.min = v;
          } else {
            s.stat = st.substr(0, st.find('_'));
            (st.ends_with("_min") ? s.bound.min : s.bound.max) = v;
          }
          e.signals.push_back(s);
        }
        if (!any) ri.error("", "give at least one of max, min, abs_max, reaches, final_min, final_max, mean_min, mean_max");
        ri.finish();
      }
    }
  }
  const YAML::Node metrics = r.child("metrics");
  if (metrics.IsDefined() && !metrics.IsNull()) {
    if (!metrics.IsMap()) {
      r.error("metrics", "expected a map: metric -> {min: v, max: v}");
    } else {
      for (auto it = metrics.begin(); it != metrics.end(); ++it) {
        MetricExpect m;
        m.metric = it->first.Scalar();
        m.where = where(it->second, file);
        YamlReader ri(it->second, r.child_path("metrics") + "." + m.metric, file, d);
        if (!ri.valid()) continue;
        m.bound = read_bound(ri);
        ri.finish();
        e.metrics.push_back(m);
      }
    }
  }
  r.finish();
  return e;
}

// PATH=VALUE for every entry of a `set:` map, in file order
void read_sets(YamlReader& r, std::vector<std::string>& out) {
  const YAML::Node set = r.child("set");
  if (!set.IsDefined() || set.IsNull()) return;
  if (!set.IsMap()) {
    r.error("set", "expected a map: PATH: VALUE (as --set PATH=VALUE takes them)");
    return;
  }
  for (auto it = set.begin(); it != set.end(); ++it) out.push_back(it->first.Scalar() + "=" + flow(it->second));
}

// uniform in [0, 1) from 53 bits: the same on every platform
double unit(std::uint64_t x) { return static_cast<double>(x >> 11) * 0x1.0p-53; }

std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.6g", v);
  return buf;
}

// The sweep's points: each a list of PATH=VALUE. Empty when the case has no sweep.
std::vector<std::vector<std::string>> read_sweep(YamlReader& r, const std::string& file, Diagnostics& d) {
  std::vector<std::vector<std::string>> points;
  const YAML::Node sweep = r.child("sweep");
  if (!sweep.IsDefined() || sweep.IsNull()) return points;
  YamlReader s(sweep, r.child_path("sweep"), file, d);
  if (!s.valid()) return points;
  const YAML::Node grid = s.child("grid");
  const YAML::Node random = s.child("random");
  if (grid.IsDefined() == random.IsDefined()) {
    s.error("", "give exactly one of `grid` (PATH: [values...]) or `random` ({seed, count, ranges})");
    s.finish();
    return points;
  }
  if (grid.IsDefined()) {
    if (!grid.IsMap() || grid.size() == 0) {
      s.error("grid", "expected a map PATH: [value, ...]");
    } else {
      // the number of points first, without overflow, so that a huge grid is refused
      // before anything is expanded
      std::optional<std::uint64_t> count = 1;
      for (auto it = grid.begin(); it != grid.end(); ++it) {
        if (!it->second.IsSequence() || it->second.size() == 0) {
          d.error(control::loc_of(it->second, file), s.child_path("grid") + "." + it->first.Scalar(),
                  "expected a non-empty list of values");
          return {};
        }
        if (count) count = times(*count, it->second.size());
      }
      if (!count || *count > kMaxSweepPoints) {
        d.error(control::loc_of(grid, file), s.child_path("grid"),
                (count ? std::to_string(*count) : std::string("more than 18446744073709551615")) +
                    " points (the product of the lists' lengths), more than the cap of " +
                    std::to_string(kMaxSweepPoints) + ": split the sweep into several cases");
        return {};
      }
      points.push_back({});
      for (auto it = grid.begin(); it != grid.end(); ++it) {
        const std::string path = it->first.Scalar();
        std::vector<std::vector<std::string>> next;
        for (const auto& p : points)
          for (std::size_t i = 0; i < it->second.size(); ++i) {
            next.push_back(p);
            next.back().push_back(path + "=" + flow(it->second[i]));
          }
        points = std::move(next);
      }
    }
  } else {
    YamlReader rr(random, s.child_path("random"), file, d);
    if (rr.valid()) {
      const auto seed = static_cast<std::uint64_t>(rr.integer("seed", 1, control::Range::at_least(0)));
      const int count =
          rr.integer("count", 1, control::Range::between(1, static_cast<double>(kMaxSweepPoints)));
      const YAML::Node ranges = rr.child("ranges");
      std::vector<std::pair<std::string, std::pair<double, double>>> rs;
      if (!ranges.IsMap() || ranges.size() == 0) {
        rr.error("ranges", "expected a map PATH: [low, high]");
      } else {
        for (auto it = ranges.begin(); it != ranges.end(); ++it) {
          const std::string path = it->first.Scalar();
          double lo = 0, hi = 0;
          bool ok = it->second.IsSequence() && it->second.size() == 2;
          if (ok) {
            try {
              lo = it->second[0].as<double>();
              hi = it->second[1].as<double>();
            } catch (const YAML::Exception&) {
              ok = false;
            }
          }
          if (!ok || !(lo <= hi)) {
            d.error(control::loc_of(it->second, file), rr.child_path("ranges") + "." + path,
                    "expected [low, high] with low <= high");
            continue;
          }
          rs.push_back({path, {lo, hi}});
        }
        // splitmix64: a fixed, documented stream per seed
        std::uint64_t state = seed;
        auto next = [&state]() {
          std::uint64_t z = (state += 0x9e3779b97f4a7c15ULL);
          z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
          z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
          return z ^ (z >> 31);
        };
        for (int i = 0; i < count; ++i) {
          std::vector<std::string> p;
          for (const auto& [path, range] : rs)
            p.push_back(path + "=" + number_text(range.first + (range.second - range.first) * unit(next())));
          points.push_back(p);
        }
      }
      rr.finish();
    }
  }
  s.finish();
  return points;
}

}  // namespace

Suite load_suite(const std::string& file, Diagnostics& d) {
  Suite suite;
  suite.file = file;
  suite.name = fs::path(file).stem().string();
  std::string text;
  const std::string unreadable = control::read_text_file(file, text);
  if (!unreadable.empty()) {
    d.error({file, 0, 0}, "", "cannot read the suite file: " + unreadable);
    return suite;
  }
  const std::optional<YAML::Node> doc = control::parse_yaml_document(text, file, d);
  if (!doc) return suite;
  YAML::Node root = *doc;
  resolve_merges(root);
  YamlReader top(root, "", file, d);
  if (!top.valid()) return suite;
  if (top.has("name")) {
    suite.name = top.string("name");
    if (const std::string why = unsafe_name_reason(suite.name); !why.empty())
      top.error("name", "`" + printable(suite.name) + "` cannot be a folder name (" + why + "): expected " + kSafeNameRule);
  } else if (const std::string why = unsafe_name_reason(suite.name); !why.empty()) {
    d.error({file, 1, 1}, "name",
            "the file's stem `" + printable(suite.name) + "` cannot be a folder name (" + why + "): give `name:`, " +
                kSafeNameRule);
  }
  const fs::path dir = fs::absolute(fs::path(file)).parent_path();

  const YAML::Node defaults = top.child("defaults");
  YAML::Node default_expect;
  std::string default_scene;
  std::vector<std::string> default_sets;
  std::optional<std::uint64_t> default_seed;
  std::optional<double> default_duration;
  double default_timeout = 120.0;
  if (defaults.IsDefined() && !defaults.IsNull()) {
    YamlReader r(defaults, "defaults", file, d);
    if (r.valid()) {
      default_scene = r.string("scene");
      read_sets(r, default_sets);
      if (r.has("seed")) default_seed = static_cast<std::uint64_t>(r.integer("seed", 1, control::Range::at_least(0)));
      default_duration = r.optional_number("duration_s", control::Range::positive_only());
      default_timeout = r.number("timeout_s", 120.0, control::Range::positive_only());
      default_expect = r.child("expect");
      r.finish();
    }
  }

  const YAML::Node cases = top.child("cases");
  if (!cases.IsSequence() || cases.size() == 0) {
    top.error("cases", "expected a non-empty list of cases");
    top.finish();
    return suite;
  }
  std::set<std::string> names;
  for (std::size_t i = 0; i < cases.size(); ++i) {
    const YAML::Node name_node = cases[i].IsMap() ? cases[i]["name"] : YAML::Node();
    const std::string given = name_node.IsDefined() && name_node.IsScalar() ? name_node.Scalar() : "";
    const bool safe = unsafe_name_reason(given).empty() && given != "results.json";
    const std::string path = "cases." + (given.empty() || !safe ? std::to_string(i) : given);
    YamlReader r(cases[i], path, file, d);
    if (!r.valid()) continue;
    SuiteCase c;
    c.where = where(cases[i], file);
    c.name = r.required_string("name");
    const std::string& item = path;
    std::string scene = r.string("scene", default_scene);
    if (scene.empty()) r.error("scene", "missing: give `scene` here or in `defaults`");
    const fs::path scene_path = fs::path(scene).is_absolute() ? fs::path(scene) : dir / scene;
    c.scene = scene_path.lexically_normal().string();
    if (!scene.empty() && !fs::exists(scene_path)) r.error("scene", "no such scene file: " + c.scene);
    c.sets = default_sets;
    read_sets(r, c.sets);
    c.seed = default_seed;
    if (r.has("seed")) c.seed = static_cast<std::uint64_t>(r.integer("seed", 1, control::Range::at_least(0)));
    c.duration_s = default_duration;
    if (auto v = r.optional_number("duration_s", control::Range::positive_only())) c.duration_s = v;
    c.timeout_s = r.number("timeout_s", default_timeout, control::Range::positive_only());
    const YAML::Node expect = merge(default_expect, r.child("expect"), {"signals", "metrics"});
    c.expect = read_expect(expect, item + ".expect", file, d);
    if (c.expect.where.empty()) c.expect.where = c.where;
    const std::vector<std::vector<std::string>> points = read_sweep(r, file, d);
    r.finish();
    if (c.name.empty()) continue;
    // the name becomes the case's folder under --out: refused unless safe as it is
    if (const std::string why = unsafe_name_reason(c.name); !why.empty()) {
      d.error(control::loc_of(cases[i]["name"], file), item + ".name",
              "`" + printable(c.name) + "` cannot be a folder name (" + why + "): expected " + kSafeNameRule);
      continue;
    }
    if (c.name == "results.json") {
      d.error(control::loc_of(cases[i]["name"], file), item + ".name",
              "`results.json` is the suite's own file in --out; give the case another name");
      continue;
    }

    std::vector<SuiteCase> expanded;
    if (points.empty()) {
      expanded.push_back(c);
    } else {
      for (std::size_t p = 0; p < points.size(); ++p) {
        SuiteCase x = c;
        x.name = c.name + "." + std::to_string(p);
        x.params = points[p];
        for (const std::string& s : points[p]) x.sets.push_back(s);
        expanded.push_back(std::move(x));
      }
    }
    if (suite.cases.size() + expanded.size() > kMaxSuiteCases) {
      d.error(control::loc_of(cases[i], file), item,
              "the suite expands to more than " + std::to_string(kMaxSuiteCases) + " cases here (" +
                  std::to_string(suite.cases.size() + expanded.size()) + "): split it into several suites");
      break;
    }
    for (SuiteCase& x : expanded) {
      if (!names.insert(x.name).second)
        d.error(control::loc_of(cases[i], file), item, "case name `" + x.name + "` given twice");
      suite.cases.push_back(std::move(x));
    }
  }
  top.finish();
  return suite;
}

std::vector<SuiteCase> shard_cases(const std::vector<SuiteCase>& cases, int index, int count) {
  std::vector<SuiteCase> out;
  for (std::size_t i = static_cast<std::size_t>(index - 1); i < cases.size(); i += static_cast<std::size_t>(count))
    out.push_back(cases[i]);
  return out;
}

bool glob_match(const std::string& pattern, const std::string& text) {
  return fnmatch(pattern.c_str(), text.c_str(), 0) == 0;
}

}  // namespace dexphase::apps
