#include "backends/backends.hpp"

#include "backends/run_can.hpp"
#include "backends/run_dds.hpp"

namespace dexphase::apps {
namespace {

int run_dds_request(const RunRequest& r) { return run_dds(r.scene, r.duration_s, r.out, r.signals, r.hil); }
int run_can_request(const RunRequest& r) { return run_can(r.scene, r.duration_s, r.out, r.signals, r.hil); }

std::vector<std::string> names_of(bool plant) {
  std::vector<std::string> out;
  for (const Backend& b : backends())
    if (plant ? b.plant != nullptr : b.run != nullptr) out.push_back(b.name);
  return out;
}

const Backend* find(const std::string& name, bool plant) {
  for (const Backend& b : backends())
    if (name == b.name && (plant ? b.plant != nullptr : b.run != nullptr)) return &b;
  return nullptr;
}

}  // namespace

const std::vector<Backend>& backends() {
  static const std::vector<Backend> table = {
      {"sim", &run_sim, nullptr},
      {"dds", &run_dds_request, &make_dds_plant_bus},
      {"can", &run_can_request, &make_can_plant_bus},
  };
  return table;
}

std::vector<std::string> run_backend_names() { return names_of(false); }
std::vector<std::string> plant_backend_names() { return names_of(true); }
const Backend* find_run_backend(const std::string& name) { return find(name, false); }
const Backend* find_plant_backend(const std::string& name) { return find(name, true); }

std::string unknown_backend(const std::string& option, const std::string& name, const std::vector<std::string>& names) {
  std::string list;
  for (const std::string& n : names) list += (list.empty() ? "" : ", ") + n;
  return option + " " + name + ": unknown backend (expected one of " + list + ")";
}

}  // namespace dexphase::apps
