/* The assimp path: an OBJ and its MTL, then a small estimate. The input is
 * the OBJ; after a line "#MTL" the rest is in.mtl (seeds name it with
 * "mtllib in.mtl"). */
#include "fuzz.h"

#include <string.h>
#include <unistd.h>

int fuzz_run_file(const char *path) { return fuzz_load_estimate(path); }

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char sep[] = "\n#MTL\n";
    size_t obj = size;
    for (size_t i = 0; i + sizeof sep - 1 <= size; i++)
        if (memcmp(data + i, sep, sizeof sep - 1) == 0) {
            obj = i + 1;
            break;
        }
    const char *mtl = fuzz_write("in.mtl", data + obj, size - obj);
    const char *path = mtl ? fuzz_write("in.obj", data, obj) : NULL;
    if (path) {
        fuzz_run_file(path);
        unlink(path);
    }
    if (mtl)
        unlink(mtl);
    return 0;
}
