#include "models/io/module_file.h"

#include <sstream>

#include "core/base/error.h"
#include "core/base/file_util.h"
#include "core/io/zip_check.h"

namespace higs {

void save_module_file(const std::string& path, const torch::nn::Module& module,
                      const std::string& kind, const Json& config) {
  torch::serialize::OutputArchive archive;
  module.save(archive);
  archive.write("config", c10::IValue(config.dump()));
  archive.write("kind", c10::IValue(kind));
  std::ostringstream bytes;
  archive.save_to(bytes);
  write_file_atomic(path, bytes.str());
}

void read_module_file(
    const std::string& path, const std::string& kind, const std::string& what,
    const std::function<void(const Json& config, torch::serialize::InputArchive& archive)>& load) {
  const std::string where = what + " file '" + path + "'";
  const std::string bytes = read_file(path);
  if (bytes.size() < 4 || bytes.compare(0, 2, "PK") != 0) {
    throw Error(where + " is not a HIGS weights file (no archive header)");
  }
  verify_zip_archive(bytes, where);
  try {
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    c10::IValue stored_kind, text;
    if (!archive.try_read("kind", stored_kind)) {
      throw Error(where + " is not a HIGS " + kind + " file (it has no 'kind' record; a TorchScript export or "
                  "another program's archive?)");
    }
    if (!stored_kind.isString() || stored_kind.toStringRef() != kind) {
      throw Error(where + " does not hold an " + kind + " (it holds " +
                  (stored_kind.isString() ? "'" + stored_kind.toStringRef() + "'" : "no kind") + ")");
    }
    archive.read("config", text);
    load(Json::parse(text.toStringRef()), archive);
  } catch (const c10::Error& e) {
    throw Error(where + " is truncated, corrupt or of another architecture: " +
                e.what_without_backtrace());
  } catch (const Json::exception& e) {
    throw Error(where + " has an unreadable config record: " + e.what());
  } catch (const Error& e) {
    const std::string msg = e.what();
    throw Error(msg.rfind(where, 0) == 0 ? msg : where + ": " + msg);
  } catch (const std::exception& e) {  // LibTorch's unpickler reports with other types
    const std::string w = e.what();
    throw Error(where + " is corrupt: its records cannot be unpickled" + (w.empty() ? "" : ": " + w.substr(0, 200)));
  }
}

}  // namespace higs
