// LD_PRELOAD'ed into the processes of the ASan + UBSan test run (scripts/sanitize.sh), not part
// of natlab: dlclose of Mesa's DRI driver (swrast_dri.so, llvmpipe) does nothing, so the driver
// stays mapped until the process ends.
//
// Why: Mesa allocates a few objects on the first draw call (two of 56 bytes, reached from its
// first draw in Overlay::quad) that only its own static data points to. When SDL_QuitSubSystem
// unloads libGL and with it the driver, LeakSanitizer no longer scans that data and reports
// the objects as a 112-byte "indirect leak" from an unmapped module that it cannot name (it
// prints libasan.so+0x58edd3). With the driver mapped they are reachable, as they are in every
// run: no report, and no suppression that would have to match an unnamed frame.
#include <dlfcn.h>
#include <link.h>

#include <cstring>

extern "C" int dlclose(void* handle) {
  using Dlclose = int (*)(void*);
  static const auto real = reinterpret_cast<Dlclose>(dlsym(RTLD_NEXT, "dlclose"));
  link_map* map = nullptr;
  if (dlinfo(handle, RTLD_DI_LINKMAP, &map) == 0 && map && std::strstr(map->l_name, "_dri.so"))
    return 0;
  return real(handle);
}
