// KHR_draco_mesh_compression through libdraco: decoding behind the C
// interface of draco.h. Every draco call runs inside a try block: nothing
// C++ (exceptions, bad_alloc) escapes into the C reader.
#include "draco.h"

#include <draco/compression/decode.h>
#include <draco/mesh/mesh.h>

#include <memory>
#include <new>

struct texres__draco_mesh {
    std::unique_ptr<draco::Mesh> mesh;
};

extern "C" const char *texres__draco_decode(const uint8_t *data, size_t size, texres__draco_mesh **out,
                                            uint32_t *out_points, uint32_t *out_faces)
{
    try {
        draco::DecoderBuffer buf;
        buf.Init(reinterpret_cast<const char *>(data), size);
        auto type = draco::Decoder::GetEncodedGeometryType(&buf);
        if (!type.ok() || type.value() != draco::TRIANGULAR_MESH)
            return "not a Draco triangle mesh";
        draco::Decoder dec;
        auto res = dec.DecodeMeshFromBuffer(&buf);
        if (!res.ok())
            return "Draco data does not decode";
        std::unique_ptr<texres__draco_mesh> m(new texres__draco_mesh);
        m->mesh = std::move(res).value();
        *out_points = m->mesh->num_points();
        *out_faces = m->mesh->num_faces();
        *out = m.release();
        return nullptr;
    } catch (const std::bad_alloc &) {
        return "out of memory decoding Draco data";
    } catch (...) {
        return "Draco data does not decode";
    }
}

extern "C" const char *texres__draco_attribute(const texres__draco_mesh *m, uint32_t unique_id, int ncomp, float *out)
{
    try {
        const draco::PointAttribute *a = m->mesh->GetAttributeByUniqueId(unique_id);
        if (!a)
            return "the Draco data has no such attribute";
        if (a->num_components() != ncomp)
            return "the Draco attribute has another number of components";
        uint32_t n = m->mesh->num_points();
        for (uint32_t i = 0; i < n; i++) {
            draco::AttributeValueIndex v = a->mapped_index(draco::PointIndex(i));
            if (v.value() >= a->size() || !a->ConvertValue<float>(v, (int8_t)ncomp, out + (size_t)i * (size_t)ncomp))
                return "a Draco attribute value does not convert";
        }
        return nullptr;
    } catch (...) {
        return "a Draco attribute does not decode";
    }
}

extern "C" void texres__draco_faces(const texres__draco_mesh *m, uint32_t *out)
{
    uint32_t n = m->mesh->num_faces();
    for (uint32_t f = 0; f < n; f++) {
        const draco::Mesh::Face &face = m->mesh->face(draco::FaceIndex(f));
        for (int k = 0; k < 3; k++)
            out[(size_t)f * 3 + (size_t)k] = face[k].value();
    }
}

extern "C" void texres__draco_release(texres__draco_mesh *m) { delete m; }
