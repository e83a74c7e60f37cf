/* The scalar builds of resize.c and content.c (simd_ref.c: the same
 * sources with their SSE paths compiled out, under ref_ names), against
 * which test_simd checks that the vector paths give the same bits. */
#ifndef TEXRES_TEST_SIMD_REF_H
#define TEXRES_TEST_SIMD_REF_H

#include "estimate/content.h"

texres_result ref_resize(texres_context *ctx, const texres__pixels *src, int width, int height,
                         const texres__resize_options *opts, const char *name, texres__pixels *out);
texres_result ref_resizer_create(texres_context *ctx, texres__resizer **out);
void ref_resizer_release(texres__resizer *rz);
texres_result ref_resizer_run(texres__resizer *rz, const texres__pixels *src, texres__pixels *dst,
                              const texres__resize_options *opts, const char *name);
float ref_toksvig_roughness(float roughness, float len);
float ref_srgb_to_linear(float v);
float ref_linear_to_srgb(float v);

void ref_content_layout(int w, int h, int out_tiles[2], int *out_bands);
void ref_make_taps(texres__tap *t, int n, int hn);
texres_result ref_content_analyze(texres_context *ctx, const texres__pixels *px, texres__resize_kind kind, int serial,
                                  float coverage, const uint8_t *cover, const char *name, texres__content *out);
void ref_content_free(texres_context *ctx, texres__content *c);
texres_result ref_content_cache_load(texres_context *ctx, const char *dir, uint64_t key, int w, int h,
                                     texres__content *out);
texres_result ref_content_cache_save(texres_context *ctx, const char *dir, uint64_t key, const texres__content *c);

#endif
