#include "vtkbackend.h"

#include <dlfcn.h>

#include <filesystem>
#include <mutex>
#include <string>

namespace handeye::meshplugin {

namespace {
constexpr const char* kLibrary = "libhandeye_meshvtk.so";
}

Result<const meshvtk::Api*> vtkApi() {
  static std::mutex lock;
  static const meshvtk::Api* api = nullptr;
  static std::string error;
  std::lock_guard<std::mutex> guard(lock);
  if (api) return api;
  if (!error.empty()) return fail(error);
  std::string tried;
  void* handle = nullptr;
  Dl_info self{};
  if (dladdr(reinterpret_cast<void*>(&vtkApi), &self) && self.dli_fname) {
    const auto beside = std::filesystem::path(self.dli_fname).parent_path() / ".." / ".." / kLibrary;
    handle = dlopen(beside.c_str(), RTLD_NOW | RTLD_LOCAL);
    if (!handle) tried = dlerror();
  }
  if (!handle) handle = dlopen(kLibrary, RTLD_NOW | RTLD_LOCAL);
  if (!handle) {
    const char* why = dlerror();
    error = std::string("cannot load the VTK part of the mesh plugin (") + kLibrary + "): " +
            (why ? why : tried.c_str());
    return fail(error);
  }
  using Entry = const meshvtk::Api* (*)();
  auto entry = reinterpret_cast<Entry>(dlsym(handle, "handeye_meshvtk_api"));
  const meshvtk::Api* table = entry ? entry() : nullptr;
  if (!table || table->version != meshvtk::kApiVersion) {
    error = std::string(kLibrary) + " is from another build (no handeye_meshvtk_api version " +
            std::to_string(meshvtk::kApiVersion) + ")";
    return fail(error);
  }
  api = table;
  return api;
}

}  // namespace handeye::meshplugin
