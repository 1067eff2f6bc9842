// Linked into the programs that run the Khronos validation layer in AddressSanitizer builds:
// every gpu-labelled test binary (coab_add_test in tests/CMakeLists.txt) and, with COAB_SANITIZE,
// coabstract itself (its CLI tests run it with COAB_VULKAN_VALIDATION=1).
#include <dlfcn.h>

// AddressSanitizer builds: the Khronos validation layer (1.3.239, Debian 12) leaks a few
// hundred of its own allocations per instance (all frames inside the layer; none without
// validation). The loader unloads the layer at vkDestroyInstance, after which LeakSanitizer
// cannot name the module, so the layer is pinned in memory here (RTLD_NODELETE, before any
// instance exists) and its leaks are suppressed by module name. Without ASan both are inert.
extern "C" const char* __lsan_default_suppressions() {
  return "leak:libVkLayer_khronos_validation.so\n";
}
namespace {
[[maybe_unused]] const void* const kPinnedValidationLayer =
    dlopen("libVkLayer_khronos_validation.so", RTLD_NOW | RTLD_NODELETE);
}  // namespace
