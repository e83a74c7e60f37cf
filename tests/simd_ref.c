/* resize.c compiled again without its SSE paths, every external name
 * renamed to ref_ (the library's own stay as they are; the header, already
 * included, is skipped by its guard). simd_ref_content.c does content.c. */
#include "simd_ref.h"

#define TEXRES_RESIZE_SCALAR 1
#define texres__resize ref_resize
#define texres__resizer_create ref_resizer_create
#define texres__resizer_release ref_resizer_release
#define texres__resizer_run ref_resizer_run
#define texres__resize_chains ref_resize_chains
#define texres__toksvig_roughness ref_toksvig_roughness
#define texres__srgb_to_linear ref_srgb_to_linear
#define texres__linear_to_srgb ref_linear_to_srgb

#include "image/resize.c"
