#include "core/base/config.h"

#include "core/base/file_util.h"

#include <filesystem>
#include <fstream>
#include <sstream>

namespace higs {

ConfigReader::ConfigReader(const Json& j, std::string path) : j_(j), path_(std::move(path)) {
  if (!j_.is_object() && !j_.is_null()) {
    throw Error("config key '" + (path_.empty() ? std::string("<root>") : path_) +
                "': expected object, got " + j_.type_name());
  }
}

std::string config_key_path(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

std::string ConfigReader::key_path(const std::string& key) const { return config_key_path(path_, key); }

const Json* ConfigReader::find(const char* key) {
  read_.insert(key);
  if (j_.is_null()) return nullptr;
  auto it = j_.find(key);
  return it == j_.end() ? nullptr : &*it;
}

void ConfigReader::finish() const {
  if (j_.is_null()) return;
  for (auto it = j_.begin(); it != j_.end(); ++it) {
    if (!read_.count(it.key())) {
      std::string known;
      for (const auto& k : read_) known += (known.empty() ? "" : ", ") + k;
      throw Error("unknown config key '" + key_path(it.key()) + "' (known here: " + known + ")");
    }
  }
}

void config_require(bool ok, const std::string& path, const std::string& message,
                    const Json& value) {
  if (!ok) throw Error("config key '" + path + "': " + message + " (got " + value.dump() + ")");
}

Json load_json_file(const std::string& file) {
  std::ifstream in(file);
  if (!in) throw Error("cannot open JSON file '" + file + "'");
  try {
    return Json::parse(in);
  } catch (const Json::exception& e) {  // syntax errors and out-of-range numbers alike
    throw Error("cannot parse JSON file '" + file + "': " + e.what());
  }
}

void apply_override(Json& doc, const std::string& assignment) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0) {
    throw Error("--set expects key.path=value, got '" + assignment + "'");
  }
  const std::string key = assignment.substr(0, eq);
  const std::string text = assignment.substr(eq + 1);
  Json value = Json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (value.is_discarded()) value = text;

  Json* node = &doc;
  std::stringstream parts(key);
  std::string part, walked;
  std::vector<std::string> names;
  while (std::getline(parts, part, '.')) {
    if (part.empty()) throw Error("--set: empty component in key '" + key + "'");
    names.push_back(part);
  }
  for (size_t i = 0; i < names.size(); ++i) {
    if (!node->is_object()) {
      if (!node->is_null()) throw Error("--set " + key + ": '" + walked + "' is not an object");
      *node = Json::object();
    }
    walked += (walked.empty() ? "" : ".") + names[i];
    node = &(*node)[names[i]];
  }
  *node = value;
}

void check_sections(const Json& doc, const std::set<std::string>& known) {
  if (!doc.is_object()) throw Error("config: expected a JSON object at the top level");
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    if (!known.count(it.key())) {
      std::string list;
      for (const auto& k : known) list += (list.empty() ? "" : ", ") + k;
      throw Error("unknown config section '" + it.key() + "' (known: " + list + ")");
    }
  }
}

}  // namespace higs

namespace higs {

void write_effective_config(const std::string& output_path, const Json& config) {
  const bool is_dir = std::filesystem::is_directory(output_path);
  const std::string path = is_dir ? output_path + "/config.json" : output_path + ".config.json";
  write_file_atomic(path, config.dump(2) + "\n");
}

}  // namespace higs
