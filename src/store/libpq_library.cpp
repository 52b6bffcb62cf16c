#include "store/libpq_library.h"

#include <dlfcn.h>

#include <string>

namespace mocarc::store {

namespace {

// The soname of Debian's libpq5, the one its libpq-dev headers describe.
constexpr const char* kLibPqSoname = "libpq.so.5";

Result<LibPq> load() {
  void* library = dlopen(kLibPqSoname, RTLD_NOW | RTLD_LOCAL);
  if (library == nullptr) {
    const char* why = dlerror();
    return make_error(ErrorCode::kIo, std::string("postgres: cannot load the PostgreSQL client "
                                                  "library (Debian's libpq5): ") +
                                          (why ? why : kLibPqSoname));
  }
  LibPq functions;
  std::string missing;
#define MOCARC_LIBPQ_RESOLVE(name)                                                    \
  functions.name = reinterpret_cast<decltype(functions.name)>(dlsym(library, #name)); \
  if (functions.name == nullptr) missing += std::string(missing.empty() ? "" : ", ") + #name;
  MOCARC_LIBPQ_FUNCTIONS(MOCARC_LIBPQ_RESOLVE)
#undef MOCARC_LIBPQ_RESOLVE
  // The library stays loaded for the life of the process, as a linked one would.
  if (!missing.empty()) {
    return make_error(ErrorCode::kIo, std::string("postgres: ") + kLibPqSoname +
                                          " lacks functions mocarc calls: " + missing);
  }
  return functions;
}

}  // namespace

Result<const LibPq*> load_libpq() {
  static const Result<LibPq> loaded = load();  // thread-safe: the first caller loads
  if (!loaded) return loaded.error();
  return &*loaded;
}

}  // namespace mocarc::store
