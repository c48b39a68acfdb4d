// JSON configuration: config structs keep their defaults in the struct and
// read themselves through ConfigReader, which names the full key path in
// every error and rejects unknown keys.
//
// Pattern for a config struct:
//   struct FooConfig {
//     double voxel_size_m = 0.1;
//     static FooConfig from_json(const Json& j, const std::string& path);
//     Json to_json() const;
//     void validate(const std::string& path) const;  // throws higs::Error
//   };
#pragma once
#include <nlohmann/json.hpp>

#include <cmath>
#include <limits>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "core/base/error.h"

namespace higs {

using Json = nlohmann::json;

namespace config_detail {
template <class T> struct IsVector : std::false_type {};
template <class T> struct IsVector<std::vector<T>> : std::true_type {};

// True when `j` holds a value of the JSON kind that T needs; `expected` names it.
template <class T>
bool kind_matches(const Json& j, std::string& expected) {
  if constexpr (std::is_same_v<T, bool>) {
    expected = "boolean";
    return j.is_boolean();
  } else if constexpr (std::is_integral_v<T>) {
    expected = std::is_unsigned_v<T> ? "non-negative integer" : "integer";
    if (!(std::is_unsigned_v<T> ? j.is_number_unsigned() : j.is_number_integer())) return false;
    // In T's range: 10000000000 for an int is refused, not wrapped.
    const bool fits = j.is_number_unsigned()
                          ? j.get<uint64_t>() <= static_cast<uint64_t>(std::numeric_limits<T>::max())
                          : j.get<int64_t>() >= static_cast<int64_t>(std::numeric_limits<T>::min()) &&
                                (std::is_unsigned_v<T> ||
                                 j.get<int64_t>() <= static_cast<int64_t>(std::numeric_limits<T>::max()));
    if (!fits) expected += " that fits in " + std::to_string(sizeof(T) * 8) + " bits";
    return fits;
  } else if constexpr (std::is_floating_point_v<T>) {
    expected = "number";
    return j.is_number();
  } else if constexpr (std::is_same_v<T, std::string>) {
    expected = "string";
    return j.is_string();
  } else if constexpr (IsVector<T>::value) {
    expected = "array";
    if (!j.is_array()) return false;
    std::string inner;
    for (const auto& e : j) {
      if (!kind_matches<typename T::value_type>(e, inner)) {
        expected = "array of " + inner;
        return false;
      }
    }
    return true;
  } else {
    expected = "object";
    return true;
  }
}
}  // namespace config_detail

// Reads the keys of one JSON object. Absent keys keep the struct default.
class ConfigReader {
 public:
  // `path` is the object's dotted key path ("" for the document root).
  ConfigReader(const Json& j, std::string path);

  template <class T>
  void get(const char* key, T& value) {
    const Json* v = find(key);
    if (!v) return;
    std::string expected;
    if (!config_detail::kind_matches<T>(*v, expected)) {
      throw Error("config key '" + key_path(key) + "': expected " + expected + ", got " +
                  v->type_name() + " (" + v->dump() + ")");
    }
    value = v->get<T>();
  }

  // A nested config struct with its own from_json(j, path) and to_json().
  // The keys given override the current value (its enclosing struct's
  // default), not T's own defaults: {"grid": {"margin_m": 1}} keeps the
  // levels the enclosing config chose.
  template <class T>
  void section(const char* key, T& value) {
    const Json* v = find(key);
    if (!v) return;
    Json merged = value.to_json();
    if (v->is_object() && merged.is_object()) {
      merged.merge_patch(*v);
    } else {
      merged = *v;
    }
    value = T::from_json(merged, key_path(key));
  }

  // Throws naming the first key that was never read.
  void finish() const;

  std::string key_path(const std::string& key) const;

 private:
  const Json* find(const char* key);
  const Json& j_;
  std::string path_;
  std::set<std::string> read_;
};

// v, or null when v is NaN or infinite (JSON has no such numbers).
inline Json finite_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

// "path.key" ("key" at the root): the dotted key path errors name.
std::string config_key_path(const std::string& path, const std::string& key);

// Throws "config key 'path': <message> (got value)" when `ok` is false.
void config_require(bool ok, const std::string& path, const std::string& message,
                    const Json& value);

// Parses a JSON file; errors name the file and the parse position.
Json load_json_file(const std::string& file);

// Applies one "--set a.b.c=value" override. The value is parsed as JSON when
// it is valid JSON (numbers, booleans, arrays), else taken as a string.
void apply_override(Json& doc, const std::string& assignment);

// Writes the effective configuration of an output beside it: for an output
// file "a/b.ext" the file "a/b.ext.config.json", for an output folder
// "DIR/config.json". Atomic write.
void write_effective_config(const std::string& output_path, const Json& config);

// Rejects top-level sections that no command of the application knows.
void check_sections(const Json& doc, const std::set<std::string>& known);

}  // namespace higs
