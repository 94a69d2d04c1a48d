// The driver classes a config can name for the other vehicles.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace sarad::sim {

// other_vehicles_type's classes (highway-env's vehicle/behavior.py): IDMVehicle,
// and LinearVehicle with its subclasses AggressiveVehicle and DefensiveVehicle
// (docs/spec/road-network.md s.6-7). The ego and road objects keep kIdm.
enum class DriverClass : uint8_t { kIdm, kLinear, kAggressive, kDefensive };

// other_vehicles_type's class path of `driver` ("highway_env.vehicle.behavior.IDMVehicle", ...).
const char* driver_class_path(DriverClass driver);
// The class of such a path; empty if it is none of the four.
std::optional<DriverClass> driver_class_from_path(std::string_view path);
// The four paths, comma-separated (for error messages).
std::string driver_class_paths();

}  // namespace sarad::sim
