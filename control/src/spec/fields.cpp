#include "dexphase/control/spec/fields.hpp"

#include <sstream>

#include "spec/scene_reading.hpp"

namespace dexphase::control {

void FieldReader::operator()(const std::string& key, double& field, const char*, Range range) {
  if (left(key)) return;
  field = r_.number(key, field, range);
}

void FieldReader::operator()(const std::string& key, int& field, const char*, Range range) {
  if (left(key)) return;
  field = r_.integer(key, field, range);
}

void FieldReader::operator()(const std::string& key, bool& field, const char*) {
  if (!left(key)) field = r_.boolean(key, field);
}

void FieldReader::operator()(const std::string& key, std::string& field, const char*) {
  if (left(key)) return;
  field = r_.string(key, field);
}

void FieldReader::operator()(const std::string& key, Eigen::Vector3d& field, const char* unit, Range range) {
  if (left(key)) return;
  const Eigen::Vector3d v = r_.vec3(key, field);
  const bool below = range.min && v.minCoeff() < *range.min;
  const bool above = range.max && v.maxCoeff() > *range.max;
  if (!below && !above) {
    field = v;
    return;
  }
  std::ostringstream os;
  os << "expected 3 numbers in [" << (range.min ? *range.min : -*range.max) << ", "
     << (range.max ? *range.max : -*range.min) << "] (" << unit << "), got [" << v[0] << ", " << v[1] << ", " << v[2]
     << "]";
  r_.error(key, os.str());
}

void FieldReader::operator()(const std::string& key, std::uint64_t& field, const char*) {
  if (left(key)) return;
  const YAML::Node value = r_.child(key);
  if (!value.IsDefined()) return;
  bool ok = value.IsScalar() && !value.Scalar().empty() && value.Scalar()[0] != '-';
  if (ok) {
    try {
      field = value.as<std::uint64_t>();
    } catch (const YAML::Exception&) {
      ok = false;
    }
  }
  if (!ok) r_.error(key, "expected a whole number >= 0, got " + scene::shown(value));
}

void FieldReader::required(const std::string& key, double& field, const char*, Range range) {
  if (!left(key)) field = r_.required_number(key, range);
}

void FieldReader::required(const std::string& key, std::string& field, const char*) {
  if (!left(key)) field = r_.required_string(key);
}

void FieldReader::required(const std::string& key, Eigen::Vector3d& field, const char* unit, Range range) {
  if (left(key)) return;
  scene::require(r_, key, std::string("[x, y, z] in ") + unit);
  (*this)(key, field, unit, range);
}

bool FieldReader::handled(const std::string& key) {
  if (left(key)) return true;
  const auto it = sections_.find(r_.child_path(key));
  if (it == sections_.end()) return false;
  it->second(r_);
  return true;
}

void FieldReader::section(const std::string& key) {
  if (!left(key) && !handled(key)) r_.accept(key);
}

}  // namespace dexphase::control
