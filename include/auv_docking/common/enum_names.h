#pragma once
// One table per enum of the names its values have in the configuration files and the reports, and
// the two look-ups on it, instead of a switch each way.
#include <cstddef>
#include <string>

namespace auv_docking {

template <typename Enum>
struct EnumName {
  Enum value;
  const char* name;
};

/** The name of `value` in `table`, or "unknown". */
template <typename Enum, std::size_t N>
const char* enumName(const EnumName<Enum> (&table)[N], Enum value) {
  for (const EnumName<Enum>& e : table) {
    if (e.value == value) return e.name;
  }
  return "unknown";
}

/** The value named `name` in `table`; false if there is none. */
template <typename Enum, std::size_t N>
bool enumFromName(const EnumName<Enum> (&table)[N], const std::string& name, Enum* value) {
  for (const EnumName<Enum>& e : table) {
    if (name == e.name) {
      *value = e.value;
      return true;
    }
  }
  return false;
}

/** The names of `table`, "a, b, c", for error messages. */
template <typename Enum, std::size_t N>
std::string enumNames(const EnumName<Enum> (&table)[N]) {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) s += (i ? ", " : "") + std::string(table[i].name);
  return s;
}

}  // namespace auv_docking
