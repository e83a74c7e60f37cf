/* content.c compiled again without its SSE paths, under ref_ names, and
 * resizing through the scalar resize of simd_ref.c. */
#include "simd_ref.h"

#define TEXRES_CONTENT_SCALAR 1
#define texres__resizer_create ref_resizer_create
#define texres__resizer_release ref_resizer_release
#define texres__resizer_run ref_resizer_run
#define texres__srgb_to_linear ref_srgb_to_linear
#define texres__linear_to_srgb ref_linear_to_srgb
#define texres__content_layout ref_content_layout
#define texres__make_taps ref_make_taps
#define texres__content_analyze ref_content_analyze
#define texres__content_free ref_content_free
#define texres__content_cache_load ref_content_cache_load
#define texres__content_cache_save ref_content_cache_save

#include "estimate/content.c"
