#include "train/common/checkpoint_file.h"

#include <filesystem>
#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"

namespace higs {

void write_checkpoint(const std::string& path, torch::serialize::OutputArchive& archive, const Json& meta) {
  archive.write("meta", c10::IValue(meta.dump()));
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomic(path, bytes.str());
}

Json open_checkpoint(const std::string& path, const std::string& what,
                     torch::serialize::InputArchive& archive) {
  const std::string where = "checkpoint '" + path + "'";
  if (!std::filesystem::exists(path)) throw Error(where + " does not exist (nothing to resume)");
  const std::string bytes = read_file(path);
  try {
    archive.load_from(bytes.data(), bytes.size());
    c10::IValue m;
    archive.read("meta", m);
    return Json::parse(m.toStringRef());
  } catch (const c10::Error& e) {
    throw Error(where + ": not a " + what + " checkpoint (" + e.what_without_backtrace() + ")");
  } catch (const Json::exception& e) {
    throw Error(where + ": unreadable meta record (" + e.what() + ")");
  }
}

void require_checkpoint_meta(const Json& meta, const char* key, const Json& expected, const std::string& what,
                             const std::string& where) {
  const Json found = meta.value(key, Json());
  if (found != expected) {
    throw Error(where + " was made with " + what + " " + found.dump() + ", the config asks for " + expected.dump());
  }
}

}  // namespace higs
