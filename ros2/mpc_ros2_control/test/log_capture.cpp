// Copyright 2026 The mpc-rs authors. Licensed under the Apache License, Version 2.0.

#include "log_capture.hpp"

#include <cstdarg>
#include <cstdio>
#include <mutex>

#include "rcutils/logging.h"

namespace mpc_test
{
namespace
{
std::mutex g_mutex;
std::vector<std::string> g_lines;
rcutils_logging_output_handler_t g_previous = nullptr;

void handler(
  const rcutils_log_location_t * location, int severity, const char * name,
  rcutils_time_point_value_t timestamp, const char * format, va_list * args)
{
  va_list copy;
  va_copy(copy, *args);
  char line[2048];
  std::vsnprintf(line, sizeof line, format, copy);
  va_end(copy);
  {
    std::lock_guard<std::mutex> lock(g_mutex);
    g_lines.emplace_back(line);
  }
  if (g_previous != nullptr) {
    g_previous(location, severity, name, timestamp, format, args);
  }
}
}  // namespace

void capture_logs()
{
  g_previous = rcutils_logging_get_output_handler();
  rcutils_logging_set_output_handler(handler);
}

std::vector<std::string> logged()
{
  std::lock_guard<std::mutex> lock(g_mutex);
  return g_lines;
}

void clear_logs()
{
  std::lock_guard<std::mutex> lock(g_mutex);
  g_lines.clear();
}

bool logged_containing(const std::string & text)
{
  for (const auto & line : logged()) {
    if (line.find(text) != std::string::npos) {
      return true;
    }
  }
  return false;
}

}  // namespace mpc_test
