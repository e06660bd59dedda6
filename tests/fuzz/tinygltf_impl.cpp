// tinygltf's implementation compiled from the installed header, for the fuzz build only:
// built with the fuzz tree's sanitizers and coverage, so libFuzzer sees into the JSON and
// GLB parsing and ASan checks its reads (Debian's libtinygltf.so is neither). The loader
// decodes images itself (OpenImageIO), so stb_image is left out.
#define TINYGLTF_IMPLEMENTATION
#include <tiny_gltf.h>
