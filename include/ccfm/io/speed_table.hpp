#pragma once
// The leader's speed table read from a file (the SpeedTable profile's input).
#include <filesystem>

#include "ccfm/model/leader.hpp"

namespace ccfm {

/// Reads a (time, speed) CSV table: optional header line, two numeric columns.
/// Throws InputError naming the file (and line and column for a bad cell).
SpeedTable read_speed_table(const std::filesystem::path& path);

}  // namespace ccfm
