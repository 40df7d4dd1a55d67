#pragma once
// Optional values in the exact text that carries a study's points between
// processes (sweep.cpp, parameter_sweep.cpp): absent is null, and back.
#include <optional>

#include <nlohmann/json.hpp>

namespace ccfm::detail {

template <class T>
nlohmann::json opt_json(const std::optional<T>& x) {
  return x ? nlohmann::json(*x) : nlohmann::json(nullptr);
}
template <class T>
std::optional<T> opt_from(const nlohmann::json& j) {
  return j.is_null() ? std::nullopt : std::optional<T>(j.get<T>());
}

}  // namespace ccfm::detail
