/* KHR_draco_mesh_compression: a C interface to Debian's libdraco (C++,
 * draco_shim.cc), built only with TEXRES_HAVE_DRACO. The mesh is decoded
 * once; its counts are read before the caller allocates anything, and the
 * attributes and faces are copied into the caller's arrays. No C++
 * exception or allocation failure crosses this interface. */
#ifndef TEXRES_SCENE_DRACO_H
#define TEXRES_SCENE_DRACO_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct texres__draco_mesh texres__draco_mesh;

/* Decodes a Draco mesh (triangles) from data. On success *out holds it and
 * the counts are set; on failure returns a static message (NULL: ok). */
const char *texres__draco_decode(const uint8_t *data, size_t size, texres__draco_mesh **out,
                                 uint32_t *out_points, uint32_t *out_faces);
/* Attribute unique_id (the glTF extension's attribute map) as floats,
 * ncomp per point (integer attributes normalized when the attribute says
 * so); out holds points * ncomp floats. NULL on success. */
const char *texres__draco_attribute(const texres__draco_mesh *m, uint32_t unique_id, int ncomp, float *out);
/* Faces as 3 point indices each; out holds faces * 3. */
void texres__draco_faces(const texres__draco_mesh *m, uint32_t *out);
void texres__draco_release(texres__draco_mesh *m);

#ifdef __cplusplus
}
#endif

#endif
