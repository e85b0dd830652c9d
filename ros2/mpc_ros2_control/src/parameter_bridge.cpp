// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.

#include "parameter_bridge.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace mpc_ros2_control
{
namespace
{

constexpr std::size_t kMessageLen = 1024;

/// A string from a C call of the form f(buf, len, &needed): asks for the size, then copies.
template <typename Call>
bool read_string(Call call, std::string & out)
{
  std::size_t needed = 0;
  const MpcStatus probe = call(nullptr, 0, &needed);
  if (probe != MPC_STATUS_OK && probe != MPC_STATUS_BUFFER_TOO_SMALL) {
    return false;
  }
  std::vector<char> buf(needed > 0 ? needed : 1, '\0');
  if (call(buf.data(), buf.size(), &needed) != MPC_STATUS_OK) {
    return false;
  }
  out.assign(buf.data());
  return true;
}

/// An array parameter's values: asks for the length (capacity 0), then copies.
template <typename T, typename Get>
bool read_array(Get get, std::vector<T> & out)
{
  std::size_t len = 0;
  const MpcStatus probe = get(nullptr, 0, &len);
  if (probe != MPC_STATUS_OK && probe != MPC_STATUS_BUFFER_TOO_SMALL) {
    return false;
  }
  out.assign(len, T{});
  return get(out.data(), out.size(), &len) == MPC_STATUS_OK;
}

bool read_strings(const MpcParameters * params, const char * name, std::vector<std::string> & out)
{
  std::size_t count = 0;
  // Item 0 of an empty array is "not found", but `count` is written either way.
  mpc_param_get_string(params, name, 0, nullptr, 0, nullptr, &count);
  out.assign(count, std::string());
  for (std::size_t i = 0; i < count; ++i) {
    auto call = [&](char * buf, std::size_t len, std::size_t * needed) {
        return mpc_param_get_string(params, name, i, buf, len, needed, nullptr);
      };
    if (!read_string(call, out[i])) {
      return false;
    }
  }
  return true;
}

}  // namespace

bool describe_entry(
  const MpcParameters * params, std::size_t index, TableEntry & entry, std::string & error)
{
  std::string description;
  auto name_call = [&](char * buf, std::size_t len, std::size_t *) {
      return mpc_param_describe(params, index, &entry.description, buf, len, nullptr, 0);
    };
  auto description_call = [&](char * buf, std::size_t len, std::size_t *) {
      return mpc_param_describe(params, index, &entry.description, nullptr, 0, buf, len);
    };
  // Names and descriptions are short; one generous buffer each, retried once if too small.
  std::array<char, 256> name{};
  std::vector<char> text(4096, '\0');
  if (name_call(name.data(), name.size(), nullptr) != MPC_STATUS_OK ||
    description_call(text.data(), text.size(), nullptr) != MPC_STATUS_OK)
  {
    error = "mpc_param_describe failed for parameter index " + std::to_string(index);
    return false;
  }
  entry.name = name.data();
  description = text.data();
  entry.descriptor = rcl_interfaces::msg::ParameterDescriptor();
  entry.descriptor.name = entry.name;
  // MpcParamType's values are rcl_interfaces/ParameterType's (the header says so).
  entry.descriptor.type = static_cast<std::uint8_t>(entry.description.ty);
  entry.descriptor.description = description;
  // A parameter that is not live needs a reconfigure; ROS cannot express "settable while
  // unconfigured only", so it is read-only for ROS and its value comes from the parameter file.
  entry.descriptor.read_only = !entry.description.live;
  return true;
}

bool table_value(
  const MpcParameters * params, const TableEntry & entry, rclcpp::ParameterValue & value,
  std::string & error)
{
  const char * name = entry.name.c_str();
  bool ok = false;
  switch (entry.description.ty) {
    case MPC_PARAM_TYPE_BOOL: {
        bool v = false;
        ok = mpc_param_get_bool(params, name, &v) == MPC_STATUS_OK;
        value = rclcpp::ParameterValue(v);
        break;
      }
    case MPC_PARAM_TYPE_INTEGER: {
        std::int64_t v = 0;
        ok = mpc_param_get_integer(params, name, &v) == MPC_STATUS_OK;
        value = rclcpp::ParameterValue(v);
        break;
      }
    case MPC_PARAM_TYPE_DOUBLE: {
        double v = 0.0;
        ok = mpc_param_get_double(params, name, &v) == MPC_STATUS_OK;
        value = rclcpp::ParameterValue(v);
        break;
      }
    case MPC_PARAM_TYPE_STRING: {
        std::string v;
        auto call = [&](char * buf, std::size_t len, std::size_t * needed) {
            return mpc_param_get_string(params, name, 0, buf, len, needed, nullptr);
          };
        ok = read_string(call, v);
        value = rclcpp::ParameterValue(v);
        break;
      }
    case MPC_PARAM_TYPE_INTEGER_ARRAY: {
        std::vector<std::int64_t> v;
        auto get = [&](std::int64_t * out, std::size_t capacity, std::size_t * len) {
            return mpc_param_get_integer_array(params, name, out, capacity, len);
          };
        ok = read_array(get, v);
        value = rclcpp::ParameterValue(v);
        break;
      }
    case MPC_PARAM_TYPE_DOUBLE_ARRAY: {
        std::vector<double> v;
        auto get = [&](double * out, std::size_t capacity, std::size_t * len) {
            return mpc_param_get_double_array(params, name, out, capacity, len);
          };
        ok = read_array(get, v);
        value = rclcpp::ParameterValue(v);
        break;
      }
    case MPC_PARAM_TYPE_STRING_ARRAY: {
        std::vector<std::string> v;
        ok = read_strings(params, name, v);
        value = rclcpp::ParameterValue(v);
        break;
      }
  }
  if (!ok) {
    error = "could not read the value of parameter '" + entry.name + "' from the library";
  }
  return ok;
}

MpcStatus set_table_value(
  const MpcParameters * params, const std::string & name, const rclcpp::ParameterValue & value,
  std::string & error)
{
  std::array<char, kMessageLen> err{};
  const char * n = name.c_str();
  MpcStatus status = MPC_STATUS_INVALID_ARGUMENT;
  switch (value.get_type()) {
    case rclcpp::ParameterType::PARAMETER_BOOL:
      status = mpc_param_set_bool(params, n, value.get<bool>(), err.data(), err.size());
      break;
    case rclcpp::ParameterType::PARAMETER_INTEGER:
      status = mpc_param_set_integer(params, n, value.get<std::int64_t>(), err.data(), err.size());
      break;
    case rclcpp::ParameterType::PARAMETER_DOUBLE:
      status = mpc_param_set_double(params, n, value.get<double>(), err.data(), err.size());
      break;
    case rclcpp::ParameterType::PARAMETER_STRING: {
        const std::string & s = value.get<std::string>();
        const char * values[1] = {s.c_str()};
        status = mpc_param_set_string(params, n, values, 1, false, err.data(), err.size());
        break;
      }
    case rclcpp::ParameterType::PARAMETER_INTEGER_ARRAY: {
        const auto & v = value.get<std::vector<std::int64_t>>();
        status = mpc_param_set_integer_array(params, n, v.data(), v.size(), err.data(), err.size());
        break;
      }
    case rclcpp::ParameterType::PARAMETER_DOUBLE_ARRAY: {
        const auto & v = value.get<std::vector<double>>();
        status = mpc_param_set_double_array(params, n, v.data(), v.size(), err.data(), err.size());
        break;
      }
    case rclcpp::ParameterType::PARAMETER_STRING_ARRAY: {
        const auto & v = value.get<std::vector<std::string>>();
        std::vector<const char *> items;
        items.reserve(v.size());
        for (const auto & s : v) {
          items.push_back(s.c_str());
        }
        status = mpc_param_set_string(
          params, n, items.data(), items.size(), true, err.data(), err.size());
        break;
      }
    default:
      error = "parameter '" + name + "': type " + rclcpp::to_string(value.get_type()) +
        " is not one the MPC controller uses";
      return MPC_STATUS_INVALID_ARGUMENT;
  }
  if (status != MPC_STATUS_OK) {
    error = err.data();
  }
  return status;
}

}  // namespace mpc_ros2_control
