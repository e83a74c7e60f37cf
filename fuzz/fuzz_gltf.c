/* glTF (or, built with FUZZ_GLB, GLB) load followed by a small estimate.
 * The input is the .gltf/.glb file; its external URIs resolve next to it in
 * the private folder, where nothing else is. */
#include "fuzz.h"

#include <unistd.h>

#ifdef FUZZ_GLB
#define FUZZ_NAME "in.glb"
#else
#define FUZZ_NAME "in.gltf"
#endif

int fuzz_run_file(const char *path) { return fuzz_load_estimate(path); }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    const char *path = fuzz_write(FUZZ_NAME, data, size);
    if (path) {
        fuzz_run_file(path);
        unlink(path);
    }
    return 0;
}
