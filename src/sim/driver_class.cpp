#include "sim/driver_class.h"

namespace sarad::sim {
namespace {

struct DriverClassName {
  DriverClass driver;
  const char* path;
};
constexpr DriverClassName kDriverClassNames[] = {
    {DriverClass::kIdm, "highway_env.vehicle.behavior.IDMVehicle"},
    {DriverClass::kLinear, "highway_env.vehicle.behavior.LinearVehicle"},
    {DriverClass::kAggressive, "highway_env.vehicle.behavior.AggressiveVehicle"},
    {DriverClass::kDefensive, "highway_env.vehicle.behavior.DefensiveVehicle"},
};

}  // namespace

const char* driver_class_path(DriverClass driver) {
  for (const DriverClassName& name : kDriverClassNames) {
    if (name.driver == driver) return name.path;
  }
  return kDriverClassNames[0].path;  // unreachable: every class is listed
}

std::optional<DriverClass> driver_class_from_path(std::string_view path) {
  for (const DriverClassName& name : kDriverClassNames) {
    if (name.path == path) return name.driver;
  }
  return std::nullopt;
}

std::string driver_class_paths() {
  std::string out;
  for (const DriverClassName& name : kDriverClassNames) out += (out.empty() ? "" : ", ") + std::string(name.path);
  return out;
}

}  // namespace sarad::sim
