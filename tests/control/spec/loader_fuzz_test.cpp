// A seeded mutation fuzzer for the scene loader.
//
// Every example scene (scenes/examples/*.yaml) is mutated at random, DEXPHASE_FUZZ_VARIANTS
// times in all (default 20000). Each variant must load without an exception, a crash or a
// hang. The test process runs under a memory limit (RLIMIT_AS), so a load that allocates
// without end fails the test instead of exhausting the machine; a load that spins is
// caught by its CPU time, never by the wall clock (the machine may be busy). Two kinds of
// mutation:
// - "any": text-level damage (lines deleted, duplicated, swapped or re-indented, scalars
//   replaced by random tokens, truncation, random bytes, stray brackets): the loader may
//   accept or reject, it only has to survive;
// - "must reject": a change that makes the scene invalid for certain (a threshold out of
//   [0, 1], an exit to a phase that does not exist, a required key deleted, a key renamed
//   to one that does not exist, a negative mass, a rate that is not a multiple of the
//   control rate, a name given twice, broken syntax, a bad --set): the loader must report
//   at least one error. Silently accepting one of these is a failure.
// Besides, pathological files (a lone punctuation character, nesting thousands of levels
// deep, millions of keys) each load in a child process of their own under a tight memory
// and CPU limit, and must be refused with the message that says what is wrong.
#include <gtest/gtest.h>
#include <pthread.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dexphase/control/spec/scene_loader.hpp"

namespace dexphase::control {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr std::uint64_t kSeed = 0x5CE1E5EEDull;
const std::string kExamples = std::string(DEXPHASE_SCENES_DIR) + "/examples";

struct Base {
  std::string name;
  std::string text;  // the file as written
  YAML::Node tree;   // parsed, for semantic mutations
};

struct Variant {
  std::string text;
  std::vector<Override> overrides;
  bool must_reject = false;
  std::string kind;
  std::string what;  // the mutation, for messages
};

// --- the tree, enumerated ---

// One element: its path with list items as `*` (the schema) and by name (the real path),
// and where it sits so that it can be changed.
struct Entry {
  std::string schema;
  std::string path;
  YAML::Node parent;
  std::string key;        // in a map
  std::size_t index = 0;  // in a list
  bool in_list = false;
  YAML::Node node;
  bool in_plugin = false;  // under a plugin map (its params are the registry's)
};

std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = s.find('.', start);
    out.push_back(s.substr(start, dot == std::string::npos ? std::string::npos : dot - start));
    if (dot == std::string::npos) return out;
    start = dot + 1;
  }
}

// `pattern` segments: a name, or `*` for any one segment
bool matches(const std::string& schema, const std::string& pattern) {
  std::size_t i = 0, j = 0;
  while (true) {
    const std::size_t ie = std::min(schema.find('.', i), schema.size());
    const std::size_t je = std::min(pattern.find('.', j), pattern.size());
    const bool any = je - j == 1 && pattern[j] == '*';
    if (!any && schema.compare(i, ie - i, pattern, j, je - j) != 0) return false;
    const bool schema_done = ie == schema.size(), pattern_done = je == pattern.size();
    if (schema_done || pattern_done) return schema_done && pattern_done;
    i = ie + 1;
    j = je + 1;
  }
}

bool matches_any(const std::string& schema, const std::vector<std::string>& patterns) {
  return std::any_of(patterns.begin(), patterns.end(), [&](const std::string& p) { return matches(schema, p); });
}

const std::vector<std::string> kPluginMaps = {"task.phases.*.law", "task.phases.*.trajectory", "task.phases.*.startup",
                                              "task.phases.*.alerts.*", "task.features.*",
                                              "task.phases.*.constraints.*"};

std::string item_key(const YAML::Node& item, std::size_t i) {
  if (item.IsMap()) {
    for (const char* k : {"name", "feature"}) {
      const YAML::Node& c = item;
      if (c[k].IsDefined() && c[k].IsScalar() && !c[k].Scalar().empty()) return c[k].Scalar();
    }
  }
  return std::to_string(i);
}

void walk(const YAML::Node& node, const std::string& schema, const std::string& path, bool in_plugin,
          std::vector<Entry>& out) {
  const bool plugin_here = in_plugin || matches_any(schema, kPluginMaps);
  auto join = [](const std::string& a, const std::string& b) { return a.empty() ? b : a + "." + b; };
  if (node.IsMap()) {
    for (auto it = node.begin(); it != node.end(); ++it) {
      Entry e;
      e.key = it->first.Scalar();
      e.schema = join(schema, e.key);
      e.path = join(path, e.key);
      e.parent.reset(node);
      e.node.reset(it->second);
      e.in_plugin = plugin_here && !schema.empty();
      out.push_back(e);
      walk(it->second, e.schema, e.path, plugin_here, out);
    }
  } else if (node.IsSequence()) {
    for (std::size_t i = 0; i < node.size(); ++i) {
      Entry e;
      e.in_list = true;
      e.index = i;
      e.schema = join(schema, "*");
      e.path = join(path, item_key(node[i], i));
      e.parent.reset(node);
      e.node.reset(node[i]);
      e.in_plugin = plugin_here;
      out.push_back(e);
      walk(node[i], e.schema, e.path, plugin_here, out);
    }
  }
}

std::vector<Entry> entries(const YAML::Node& root) {
  std::vector<Entry> out;
  walk(root, "", "", false, out);
  return out;
}

std::string emit(const YAML::Node& root) {
  YAML::Emitter em;
  em << root;
  return em.c_str();
}

bool is_number(const YAML::Node& n) {
  if (!n.IsScalar() || n.Scalar().empty()) return false;
  const char* s = n.Scalar().c_str();
  char* end = nullptr;
  (void)std::strtod(s, &end);
  return end != s && *end == '\0';
}

// keys whose value must be > 0, and keys whose value must be >= 0 (outside plugin params)
const std::vector<std::string> kPositiveKeys = {"mass",   "duration_s", "timeout_s",    "radius",       "length",
                                                "rate_hz", "control_rate_hz", "bandwidth_hz", "contact_area", "stiffness",
                                                "wavelength", "duration", "weight", "solver_iterations"};
const std::vector<std::string> kNonNegativeKeys = {"friction", "spinning_friction", "rolling_friction", "restitution",
                                                   "damping", "amplitude", "noise", "resolution", "gain", "t",
                                                   "retries"};

// keys that cannot be deleted without an error
const std::vector<std::string> kRequired = {
    "hand", "task", "hand.urdf", "hand.fingers.*.name", "hand.fingers.*.tip_link",
    "objects.*.name", "objects.*.shape", "objects.*.shape.*", "obstacles.*.name", "obstacles.*.shape",
    "obstacles.*.shape.*", "obstacles.*.waypoints.*.t", "obstacles.*.waypoints.*.position", "disturbances.*.name",
    "disturbances.*.type", "disturbances.*.t", "disturbances.*.impulse", "disturbances.*.force",
    "disturbances.*.duration", "task.phases", "task.features.*.name", "task.features.*.type", "task.events.*.name",
    "task.events.*.sensor.*.feature", "task.events.*.sensor.*.cdf", "task.events.*.context.*.feature",
    "task.events.*.context.*.cdf", "task.events.*.*.*.cdf.type", "task.events.*.*.*.cdf.at",
    "task.events.*.*.*.cdf.from", "task.events.*.*.*.cdf.to", "task.events.*.*.*.cdf.points",
    "task.events.*.*.*.cdf.center", "task.events.*.*.*.cdf.scale", "task.events.*.*.*.cdf.x",
    "task.events.*.*.*.cdf.y", "task.phases.*.name", "task.phases.*.chains.*.name", "task.phases.*.chains.*.entry",
    "task.phases.*.chains.*.phases", "task.phases.*.law.type", "task.phases.*.trajectory.type",
    "task.phases.*.startup.type", "task.phases.*.alerts.*.type", "task.phases.*.constraints.*.name",
    "task.phases.*.constraints.*.type", "task.phases.*.exits.*.to", "task.phases.*.exits.*.outcome",
    "task.phases.*.exits.*.retries", "task.phases.*.exits.*.exhausted", "task.phases.*.exits.*.exhausted.outcome"};

// scalars that name another element
const std::vector<std::string> kReferences = {"task.root", "task.safe_phase", "task.phases.*.chains.*.entry",
                                              "task.phases.*.chains.*.phases.*", "task.events.*.sensor.*.feature",
                                              "task.events.*.context.*.feature", "disturbances.*.object",
                                              "task.phases.*.fingers.*", "hand.urdf"};

// lists whose items are told apart by name (or, for waypoints, by increasing time)
const std::vector<std::string> kNamedLists = {
    "objects", "obstacles", "disturbances", "task.features", "task.events", "task.phases", "hand.fingers",
    "task.phases.*.chains", "task.phases.*.constraints", "task.events.*.sensor", "task.events.*.context",
    "obstacles.*.waypoints"};

const std::vector<std::string> kTokens = {
    "",     "0",    "-1",        "-1e308", "1e308", "1e999", "nan",  ".nan", ".inf", "-.inf",  "abc",      "~",
    "null", "true", "[]",        "{}",     "[1, 2]", "'q'",   "\"dq\"", "&a",   "*a",   "!!str 1", "0x10",     "1_000",
    "%",    "@",    "`",         "|",      ">",      "- x",   "? x",  "#",    "{a: [", "]]",     "\"unterminated"};

class Fuzzer {
 public:
  explicit Fuzzer(std::uint64_t seed) : rng_(seed) {}

  Variant make(const Base& b) {
    const int kind = pick(20);
    if (kind < 9) return any(b);
    return must_reject(b);
  }

 private:
  int pick(int n) { return std::uniform_int_distribution<int>(0, n - 1)(rng_); }
  template <class T>
  const T& pick_of(const std::vector<T>& v) { return v[static_cast<std::size_t>(pick(static_cast<int>(v.size())))]; }

  std::string random_word() {
    static const char* syll[] = {"ka", "zu", "mi", "lo", "re", "_", "x", "9", "Top", "left", "phase"};
    std::string w;
    const int n = 1 + pick(4);
    for (int i = 0; i < n; ++i) w += syll[pick(11)];
    return w;
  }

  std::string token() {
    switch (pick(4)) {
      case 0: return random_word();
      case 1: return std::to_string(std::uniform_real_distribution<double>(-1e6, 1e6)(rng_));
      default: return pick_of(kTokens);
    }
  }

  static std::vector<std::string> lines_of(const std::string& text) {
    std::vector<std::string> out;
    std::size_t start = 0;
    while (start < text.size()) {
      const std::size_t nl = text.find('\n', start);
      if (nl == std::string::npos) {
        out.push_back(text.substr(start));
        break;
      }
      out.push_back(text.substr(start, nl - start));
      start = nl + 1;
    }
    return out;
  }
  static std::string text_of(const std::vector<std::string>& lines) {
    std::string out;
    for (const auto& l : lines) out += l + "\n";
    return out;
  }

  // --- text damage: any outcome is fine, as long as the loader survives ---

  Variant any(const Base& b) {
    Variant v;
    v.kind = "any";
    std::string text = b.text;
    const int n = 1 + pick(3);
    for (int i = 0; i < n; ++i) text = damage(text, v.what);
    v.text = text;
    return v;
  }

  std::string damage(const std::string& text, std::string& what) {
    auto lines = lines_of(text);
    if (lines.empty()) return text;
    const std::size_t i = static_cast<std::size_t>(pick(static_cast<int>(lines.size())));
    switch (pick(10)) {
      case 0:
        what += "delete line " + std::to_string(i + 1) + "; ";
        lines.erase(lines.begin() + static_cast<long>(i));
        return text_of(lines);
      case 1:
        what += "duplicate line " + std::to_string(i + 1) + "; ";
        lines.insert(lines.begin() + static_cast<long>(i), lines[i]);
        return text_of(lines);
      case 2: {
        const std::size_t j = static_cast<std::size_t>(pick(static_cast<int>(lines.size())));
        what += "swap lines " + std::to_string(i + 1) + " and " + std::to_string(j + 1) + "; ";
        std::swap(lines[i], lines[j]);
        return text_of(lines);
      }
      case 3: {
        const int d = 1 + pick(4);
        what += "re-indent line " + std::to_string(i + 1) + "; ";
        if (pick(2) == 0) lines[i] = std::string(static_cast<std::size_t>(d), ' ') + lines[i];
        else lines[i].erase(0, std::min<std::size_t>(static_cast<std::size_t>(d), lines[i].find_first_not_of(' ')));
        return text_of(lines);
      }
      case 4: {
        const std::size_t colon = lines[i].find(": ");
        if (colon == std::string::npos) return text_of(lines);
        what += "replace the value on line " + std::to_string(i + 1) + "; ";
        lines[i] = lines[i].substr(0, colon + 2) + token();
        return text_of(lines);
      }
      case 5: {
        const std::size_t cut = static_cast<std::size_t>(pick(static_cast<int>(text.size()) + 1));
        what += "truncate at " + std::to_string(cut) + "; ";
        return text.substr(0, cut);
      }
      case 6: {
        std::string t = text;
        const int k = 1 + pick(8);
        for (int m = 0; m < k && !t.empty(); ++m)
          t[static_cast<std::size_t>(pick(static_cast<int>(t.size())))] = static_cast<char>(pick(256));
        what += "random bytes; ";
        return t;
      }
      case 7: {
        static const std::string brackets = "[]{},:-#&*!|>'\"%@`?";
        std::string t = text;
        t.insert(static_cast<std::size_t>(pick(static_cast<int>(t.size()) + 1)), 1,
                 brackets[static_cast<std::size_t>(pick(static_cast<int>(brackets.size())))]);
        what += "stray punctuation; ";
        return t;
      }
      case 8: {
        static const std::string lone = ",[]{}:-?&*!|>'\"%@`";
        what += "the whole file one punctuation character; ";
        return std::string(1, lone[static_cast<std::size_t>(pick(static_cast<int>(lone.size())))]);
      }
      default: {
        const std::size_t colon = lines[i].find(':');
        if (colon == std::string::npos) return text_of(lines);
        what += "delete the key on line " + std::to_string(i + 1) + "; ";
        lines[i] = lines[i].substr(colon + 1);
        return text_of(lines);
      }
    }
  }

  // --- changes that make the scene invalid for certain ---

  Variant must_reject(const Base& b) {
    for (int attempt = 0; attempt < 50; ++attempt) {
      Variant v;
      v.must_reject = true;
      YAML::Node tree = YAML::Clone(b.tree);
      auto all = entries(tree);
      const int kind = pick(12);
      std::vector<Entry> c;
      auto choose = [&](const std::function<bool(const Entry&)>& f) {
        for (const auto& e : all)
          if (f(e)) c.push_back(e);
        return !c.empty();
      };
      auto set = [&](const Entry& e, const std::string& value) {
        YAML::Node parent = e.parent;
        if (e.in_list) parent[e.index] = YAML::Load(value);
        else parent[e.key] = YAML::Load(value);
      };
      auto key_is = [](const Entry& e, const std::vector<std::string>& keys) {
        return !e.in_list && std::find(keys.begin(), keys.end(), e.key) != keys.end();
      };
      switch (kind) {
        case 0: {  // a threshold out of [0, 1]
          if (!choose([&](const Entry& e) {
                return matches_any(e.schema, {"task.events.*.preparatory", "task.events.*.commitment",
                                              "task.events.*.hysteresis"});
              }))
            continue;
          const Entry& e = pick_of(c);
          const std::string value = pick_of(std::vector<std::string>{"1.5", "-0.1", "2", "1e300", "-1e-9"});
          set(e, value);
          v.kind = "threshold";
          v.what = e.path + " = " + value;
          break;
        }
        case 1: {  // an exit to a phase that does not exist
          if (!choose([&](const Entry& e) { return matches(e.schema, "task.phases.*.exits.*"); })) continue;
          const Entry& e = pick_of(c);
          set(e, "Nowhere_" + random_word());
          v.kind = "exit target";
          v.what = e.path;
          break;
        }
        case 2: {  // a value that must be positive (or non-negative) made negative
          if (!choose([&](const Entry& e) {
                return !e.in_plugin && is_number(e.node) && (key_is(e, kPositiveKeys) || key_is(e, kNonNegativeKeys));
              }))
            continue;
          const Entry& e = pick_of(c);
          const bool positive = key_is(e, kPositiveKeys);
          const std::string value = positive ? pick_of(std::vector<std::string>{"0", "-1", "-1e9"}) : "-1";
          set(e, value);
          v.kind = "negative";
          v.what = e.path + " = " + value;
          break;
        }
        case 3: {  // a required key deleted
          if (!choose([&](const Entry& e) { return !e.in_list && matches_any(e.schema, kRequired); })) continue;
          const Entry& e = pick_of(c);
          YAML::Node parent = e.parent;
          parent.remove(e.key);
          v.kind = "required key";
          v.what = "delete " + e.path;
          break;
        }
        case 4: {  // a key renamed to one that does not exist
          if (!choose([&](const Entry& e) { return !e.in_list; })) continue;
          const Entry& e = pick_of(c);
          YAML::Node parent = e.parent;
          YAML::Node value = YAML::Clone(e.node);
          parent.remove(e.key);
          parent[e.key + "_zz"] = value;
          v.kind = "unknown key";
          v.what = "rename " + e.path;
          break;
        }
        case 5: {  // a reference to an element that does not exist
          if (!choose([&](const Entry& e) { return matches_any(e.schema, kReferences) && e.node.IsScalar(); }))
            continue;
          const Entry& e = pick_of(c);
          set(e, e.node.Scalar() + "_zz");
          v.kind = "reference";
          v.what = e.path;
          break;
        }
        case 6: {  // a named item given twice
          if (!choose([&](const Entry& e) {
                return !e.in_list && matches_any(e.schema, kNamedLists) && e.node.IsSequence() && e.node.size() > 0;
              }))
            continue;
          const Entry& e = pick_of(c);
          YAML::Node list = e.node;
          list.push_back(YAML::Clone(list[static_cast<std::size_t>(pick(static_cast<int>(list.size())))]));
          v.kind = "duplicate";
          v.what = e.path;
          break;
        }
        case 7: {  // a physics rate that is not a multiple of the control rate
          const YAML::Node& ctree = tree;
          double control = 1000.0;
          if (ctree["task"]["control_rate_hz"].IsDefined()) control = ctree["task"]["control_rate_hz"].as<double>();
          const std::string value = std::to_string(static_cast<long>(control) * (1 + pick(8)) + 7);
          tree["physics"]["rate_hz"] = YAML::Load(value);
          v.kind = "rate";
          v.what = "physics.rate_hz = " + value;
          break;
        }
        case 8: {  // a number replaced by a word
          if (!choose([&](const Entry& e) { return is_number(e.node); })) continue;
          const Entry& e = pick_of(c);
          set(e, "abc");
          v.kind = "type";
          v.what = e.path;
          break;
        }
        case 9: {  // broken syntax: an unclosed bracket at the start of a value
          auto lines = lines_of(b.text);
          std::vector<std::size_t> candidates;
          for (std::size_t i = 0; i < lines.size(); ++i) {
            const std::size_t colon = lines[i].find(": ");
            if (colon != std::string::npos && lines[i].find('#') == std::string::npos) candidates.push_back(i);
          }
          if (candidates.empty()) continue;
          const std::size_t i = pick_of(candidates);
          const std::size_t colon = lines[i].find(": ");
          lines[i].insert(colon + 2, pick(2) ? "[" : "{");
          v.text = text_of(lines);
          v.kind = "syntax";
          v.what = "unclosed bracket on line " + std::to_string(i + 1);
          return v;
        }
        default: {  // a bad --set: a bad value or a path through an element that does not exist
          v.text = b.text;
          v.kind = "override";
          if (pick(2) == 0) {
            if (!choose([&](const Entry& e) {
                  return matches_any(e.schema, {"task.events.*.preparatory", "task.events.*.commitment"}) ||
                         (!e.in_plugin && key_is(e, kPositiveKeys) && is_number(e.node));
                }))
              continue;
            const Entry& e = pick_of(c);
            v.overrides.push_back({e.path, "-" + std::to_string(1 + pick(5))});
            v.what = "--set " + e.path + "=" + v.overrides.back().value;
          } else {
            if (!choose([&](const Entry& e) { return split(e.path).size() >= 2; })) continue;
            auto parts = split(pick_of(c).path);
            parts[static_cast<std::size_t>(pick(static_cast<int>(parts.size()) - 1))] += "_zz";
            std::string path;
            for (const auto& p : parts) path += (path.empty() ? "" : ".") + p;
            v.overrides.push_back({path, "1"});
            v.what = "--set " + path + "=1";
          }
          return v;
        }
      }
      v.text = emit(tree);
      return v;
    }
    return any(b);  // no candidate in this scene
  }

  std::mt19937_64 rng_;
};

std::vector<Base> bases() {
  std::vector<Base> out;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(kExamples))
    if (e.path().extension() == ".yaml") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& f : files) {
    std::ifstream in(f);
    std::stringstream ss;
    ss << in.rdbuf();
    out.push_back({f.filename().string(), ss.str(), YAML::Load(ss.str())});
  }
  return out;
}

int variants_wanted() {
  const char* env = std::getenv("DEXPHASE_FUZZ_VARIANTS");
  if (!env || !*env) return 20000;
  return std::max(1, std::atoi(env));
}

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;  // sanitizers reserve terabytes of address space
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

// caps this process's address space (a no-op under a sanitizer, which says so)
void limit_memory(rlim_t bytes) {
  if (kSanitized) {
    std::printf("loader fuzz: built with a sanitizer, no memory limit\n");
    return;
  }
  rlimit lim{};
  getrlimit(RLIMIT_AS, &lim);
  if (lim.rlim_cur != RLIM_INFINITY && lim.rlim_cur <= bytes) return;
  lim.rlim_cur = bytes;
  if (setrlimit(RLIMIT_AS, &lim) != 0) std::printf("loader fuzz: cannot limit memory: %s\n", std::strerror(errno));
}

double thread_cpu_s(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// aborts the process, naming the variant, when one load has spun for a minute of CPU
// time (the loading thread's own CPU time: a busy machine does not make it run out)
class Watchdog {
 public:
  Watchdog() {
    pthread_getcpuclockid(pthread_self(), &clock_);
    thread_ = std::thread([this] { run(); });
  }
  ~Watchdog() {
    stop_ = true;
    thread_.join();
  }
  void begin(const Variant* v) {
    current_ = v;
    start_cpu_ = thread_cpu_s(clock_);
    busy_ = true;
  }
  void end() { busy_ = false; }

 private:
  void run() {
    while (!stop_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      if (busy_ && thread_cpu_s(clock_) - start_cpu_ > 60.0) {
        std::fprintf(stderr, "loader spins on variant (%s: %s):\n%s\n", current_.load()->kind.c_str(),
                     current_.load()->what.c_str(), current_.load()->text.c_str());
        std::abort();
      }
    }
  }
  clockid_t clock_{};
  std::atomic<bool> stop_{false};
  std::atomic<bool> busy_{false};
  std::atomic<double> start_cpu_{0.0};
  std::atomic<const Variant*> current_{nullptr};
  std::thread thread_;
};

TEST(LoaderFuzz, SurvivesEveryMutationAndRejectsInvalidOnes) {
  const auto scenes = bases();
  ASSERT_FALSE(scenes.empty());
  // the starting points are valid, as written and as re-emitted
  for (const auto& b : scenes) {
    const auto s = load_scene_string(b.text, b.name, kExamples);
    ASSERT_TRUE(s.ok()) << b.name << "\n" << s.diagnostics.str();
    const auto e = load_scene_string(emit(b.tree), b.name, kExamples);
    ASSERT_TRUE(e.ok()) << b.name << " re-emitted\n" << e.diagnostics.str();
  }

  const int wanted = variants_wanted();
  std::printf("loader fuzz: seed 0x%llx, %d variants over %zu scenes\n", static_cast<unsigned long long>(kSeed), wanted,
              scenes.size());
  limit_memory(rlim_t{4} << 30);
  Fuzzer fuzz(kSeed);
  Watchdog watchdog;
  int accepted = 0, rejected = 0, must_reject = 0, violations = 0, exceptions = 0;
  double slowest_s = 0.0, loading_s = 0.0;
  std::map<std::string, std::pair<int, int>> by_kind;  // kind -> (variants, rejected)
  for (int i = 0; i < wanted; ++i) {
    const Base& b = scenes[static_cast<std::size_t>(i) % scenes.size()];
    const Variant v = fuzz.make(b);
    LoadOptions options;
    options.overrides = v.overrides;
    watchdog.begin(&v);
    const auto t0 = Clock::now();
    bool ok = false;
    try {
      ok = load_scene_string(v.text, "fuzz.yaml", kExamples, options).ok();
    } catch (const std::exception& e) {
      ++exceptions;
      ADD_FAILURE() << "variant " << i << " (" << v.kind << ": " << v.what << ") threw: " << e.what() << "\n" << v.text;
    }
    const double dt = std::chrono::duration<double>(Clock::now() - t0).count();
    watchdog.end();
    slowest_s = std::max(slowest_s, dt);  // reported, never asserted: the machine may be busy
    loading_s += dt;
    (ok ? accepted : rejected)++;
    auto& k = by_kind[v.kind];
    ++k.first;
    if (!ok) ++k.second;
    if (v.must_reject) {
      ++must_reject;
      if (ok && ++violations <= 10)
        ADD_FAILURE() << "variant " << i << " of " << b.name << " was accepted but must be rejected (" << v.kind
                      << ": " << v.what << ")\n"
                      << v.text;
    }
  }
  std::printf("loader fuzz: variants %d, accepted %d, rejected %d, must-reject %d, must-reject violations %d, "
              "exceptions %d, slowest %.3f s, %.1f s loading in all\n",
              wanted, accepted, rejected, must_reject, violations, exceptions, slowest_s, loading_s);
  for (const auto& [kind, n] : by_kind) std::printf("  %-14s %6d variants, %6d rejected\n", kind.c_str(), n.first, n.second);
  EXPECT_EQ(violations, 0);
  EXPECT_EQ(exceptions, 0);
}

// --- pathological files, each in a child process under a memory and CPU limit ---

struct ChildLoad {
  bool exited = false;   // the child ran to its end
  std::string outcome;   // how it ended otherwise
  bool ok = false;       // the scene loaded without errors
  std::string errors;    // the diagnostics, one per line
};

// loads `text` in a child process capped at `memory` bytes of address space and 60 s of
// CPU time (CPU time, which a busy machine does not use up): a load that allocates or
// spins without end kills only the child
ChildLoad load_in_child(const std::string& text, rlim_t memory = rlim_t{1} << 30) {
  ChildLoad out;
  int fds[2];
  if (pipe(fds) != 0) {
    out.outcome = std::string("pipe: ") + std::strerror(errno);
    return out;
  }
  std::fflush(nullptr);
  const pid_t pid = fork();
  if (pid < 0) {
    out.outcome = std::string("fork: ") + std::strerror(errno);
    return out;
  }
  if (pid == 0) {
    close(fds[0]);
    if (!kSanitized) {
      rlimit mem{memory, memory};
      setrlimit(RLIMIT_AS, &mem);
    }
    rlimit cpu{60, 61};
    setrlimit(RLIMIT_CPU, &cpu);
    std::string report;
    try {
      const auto s = load_scene_string(text, "patho.yaml", kExamples);
      report = std::string(s.ok() ? "1" : "0") + s.diagnostics.str();
    } catch (const std::exception& e) {
      report = std::string("0escaped exception: ") + e.what();
    }
    std::size_t done = 0;
    while (done < report.size()) {
      const ssize_t n = write(fds[1], report.data() + done, report.size() - done);
      if (n <= 0) break;
      done += static_cast<std::size_t>(n);
    }
    _exit(0);
  }
  close(fds[1]);
  std::string report;
  char buf[4096];
  ssize_t n = 0;
  while ((n = read(fds[0], buf, sizeof buf)) > 0) report.append(buf, static_cast<std::size_t>(n));
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0 && !report.empty()) {
    out.exited = true;
    out.ok = report[0] == '1';
    out.errors = report.substr(1);
  } else if (WIFSIGNALED(status)) {
    out.outcome = std::string("killed by signal ") + std::to_string(WTERMSIG(status)) + " (" +
                  strsignal(WTERMSIG(status)) + ")";
  } else {
    out.outcome = "exited with status " + std::to_string(WEXITSTATUS(status));
  }
  return out;
}

std::string repeat(const std::string& s, std::size_t n) {
  std::string out;
  out.reserve(s.size() * n);
  for (std::size_t i = 0; i < n; ++i) out += s;
  return out;
}

struct Pathological {
  std::string name;
  std::string text;
  std::string expected;  // a part of the error
};

TEST(LoaderFuzz, LonePunctuationIsRefusedUnderAMemoryLimit) {
  // yaml-cpp 0.7's LoadAll allocated without end on a lone `,`
  const std::string chars = ",[]{}:-?&*!|>'\"%@`";
  std::vector<Pathological> cases;
  for (const char c : chars) {
    cases.push_back({std::string("`") + c + "`", std::string(1, c), ""});
    cases.push_back({std::string("`") + c + "` and a newline", std::string(1, c) + "\n", ""});
  }
  cases.push_back({"a comma after the document", "- 1\n,\n", "patho.yaml:2:1: error: YAML syntax error: unexpected `,`"});
  cases.push_back({"commas", ",,,\n", "patho.yaml:1:1: error: YAML syntax error: unexpected `,,,`"});
  for (const auto& c : cases) {
    const ChildLoad r = load_in_child(c.text);
    ASSERT_TRUE(r.exited) << c.name << ": the load did not end: " << r.outcome;
    EXPECT_FALSE(r.ok) << c.name << " was accepted";
    EXPECT_FALSE(r.errors.empty()) << c.name;
    std::printf("  %-28s %s", c.name.c_str(), r.errors.substr(0, r.errors.find('\n') + 1).c_str());
    if (!c.expected.empty()) {
      EXPECT_NE(r.errors.find(c.expected), std::string::npos) << c.name << ":\n" << r.errors;
    }
  }
  EXPECT_EQ(load_in_child(",").errors,
            "patho.yaml:1:1: error: YAML syntax error: unexpected `,`; a comma separates items only inside [...] or "
            "{...}\n");
}

TEST(LoaderFuzz, DeepNestingIsRefusedUnderAMemoryLimit) {
  const std::vector<Pathological> cases = {
      {"10000 flow lists", repeat("[", 10000) + repeat("]", 10000), "patho.yaml:1:65: error: nesting deeper than 64"},
      {"10000 flow maps", repeat("{a: ", 10000) + "1" + repeat("}", 10000), "patho.yaml:1:"},
      {"1 MB of open brackets", repeat("[", 1 << 20), "nesting deeper than 64 levels"},
      {"10000 block lists on a line", repeat("- ", 10000) + "x\n", "nesting deeper than 64 levels"},
      {"a map 200 levels deep", [] {
         std::string t;
         for (int i = 0; i < 200; ++i) t += std::string(static_cast<std::size_t>(i), ' ') + "k:\n";
         return t;
       }(), "patho.yaml:65:"},
  };
  for (const auto& c : cases) {
    const ChildLoad r = load_in_child(c.text);
    ASSERT_TRUE(r.exited) << c.name << ": the load did not end: " << r.outcome;
    EXPECT_FALSE(r.ok) << c.name << " was accepted";
    EXPECT_NE(r.errors.find(c.expected), std::string::npos) << c.name << ":\n" << r.errors;
    EXPECT_NE(r.errors.find("nesting deeper than 64 levels (maps and lists inside each other); expected at most 64"),
              std::string::npos)
        << c.name << ":\n" << r.errors;
    EXPECT_EQ(r.errors.find("bad file"), std::string::npos) << c.name;
  }
}

TEST(LoaderFuzz, HugeDocumentsAreRefusedUnderAMemoryLimit) {
  std::string keys;  // 12 MB of small keys: under the size limit, over the element cap
  for (int i = 0; i < 1000000; ++i) keys += "k" + std::to_string(i) + ": 1\n";
  std::string flow = "a: [" + repeat("0,", 3000000) + "0]\n";
  std::string under;  // 49998 keys and one again: just under the element cap, so every check runs
  for (int i = 0; i < 49998; ++i) under += "k" + std::to_string(i) + ": 1\n";
  const std::vector<Pathological> cases = {
      {"a million keys", keys, "error: more than 100000 elements (keys, values and list items); expected at most 100000"},
      {"a list of three million items", flow, "error: more than 100000 elements"},
      {"50 MB of keys", repeat(keys, 5), "patho.yaml: error: the document is "},
      {"a million documents", repeat("---\n", 1000000), "more than 100000 elements"},
      // the check for keys given twice was quadratic: a minute of CPU time on these
      {"49999 keys", under + "k7: 2\n", "patho.yaml:49999:1: error: k7: duplicate key `k7` (first given at line 8)"},
  };
  for (const auto& c : cases) {
    // the text itself is copied into the child: leave it room
    const ChildLoad r = load_in_child(c.text, (rlim_t{1} << 30) + 2 * c.text.size());
    ASSERT_TRUE(r.exited) << c.name << ": the load did not end: " << r.outcome;
    EXPECT_FALSE(r.ok) << c.name << " was accepted";
    EXPECT_NE(r.errors.find(c.expected), std::string::npos) << c.name << ":\n" << r.errors.substr(0, 2000);
  }
  EXPECT_NE(load_in_child(repeat(keys, 5)).errors.find("bytes, more than the limit of 16 MiB (16777216 bytes)"),
            std::string::npos);
}

}  // namespace
}  // namespace dexphase::control
