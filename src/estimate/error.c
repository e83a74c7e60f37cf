/* The error model of content-aware sizing (docs/estimate.md, "Error
 * model"): per-kind sensitivities and channel shares, a texture's error
 * curve from where its demand falls and what its bands hold, and the
 * knapsack over all curves. Pure functions of their inputs. */
#include "estimate.h"

#include <math.h>
#include <string.h>

/* Which channels a kind reads (glTF 2.0 and its KHR_materials_*), and the
 * measured sensitivity (bench/calibrate.c, the table in docs/estimate.md):
 * MSE of the shaded pixel per unit MSE of the map on the channels' mean. */
typedef struct kind_model {
    uint8_t channels;             /* bit c: channel c (R, G, B, A) */
    float sensitivity;
} kind_model;

#define RGB 7u
static const kind_model KIND_MODEL[TEXRES_KIND_COUNT] = {
    [TEXRES_KIND_BASE_COLOR] = {RGB, 0.20f},
    /* under a sky; delta lights multiply it by MR_LIGHT_GAIN */
    [TEXRES_KIND_METALLIC_ROUGHNESS] = {2u | 4u, 0.003f},
    [TEXRES_KIND_NORMAL] = {RGB, 0.25f},
    /* a path tracer computes occlusion itself (texres render and Cycles
     * leave the map unconnected): its resolution never shows */
    [TEXRES_KIND_OCCLUSION] = {1u, 0.0f},
    [TEXRES_KIND_EMISSIVE] = {RGB, 0.20f},
    /* StainedGlassLamp's transmission map (shared with its clearcoat) cut
     * to 512x256: 0.05 in Blender Cycles (bench/calibrate_cycles.sh,
     * 320x180), 0.013 in texres render (bench/texture_cost.c, 640x360) */
    [TEXRES_KIND_TRANSMISSION] = {1u, 0.05f},
    /* a path tracer traces the volume's real thickness: the map is a
     * rasterizer's stand-in for it (KHR_materials_volume), which texres
     * render and Blender 3.4's importer leave unread (measured 0.000 in
     * both); a rasterizer that reads it should pass
     * --sensitivity thickness=0.05 */
    [TEXRES_KIND_THICKNESS] = {2u, 0.0f},
    /* Measured in Blender Cycles (bench/calibrate_cycles.sh on
     * bench/calibration_scenes.py's scenes, 320x180, converged; the larger
     * of the sky's and a sun's; docs/estimate.md, "Sensitivities"): ToyCar's
     * clearcoat mask 0.001-0.003 under the sky, 0.007 under a sun; its
     * normal map as a clearcoat normal 0.005-0.006 and 0.008; its
     * metallic-roughness map as the coat's roughness 0.0003 at factor 0.5
     * (0.0012-0.0016 at factor 1, which is what the map's error is taken
     * at) under both; its fabric's base colour as a sheen colour 0.005-0.009,
     * as a sheen roughness (alpha) 0.005-0.010; its base colour as a
     * specular colour 0.003-0.006. Blender 3.4 reads a specular texture
     * (alpha) but leaves its values out of the Specular it computes, so the
     * strength takes the colour's value: glTF's BRDF multiplies them into
     * one F0. */
    [TEXRES_KIND_CLEARCOAT] = {1u, 0.007f},
    [TEXRES_KIND_CLEARCOAT_ROUGHNESS] = {2u, 0.0015f},
    [TEXRES_KIND_CLEARCOAT_NORMAL] = {RGB, 0.008f},
    [TEXRES_KIND_SHEEN_COLOR] = {RGB, 0.008f},
    [TEXRES_KIND_SHEEN_ROUGHNESS] = {8u, 0.010f},
    [TEXRES_KIND_SPECULAR] = {8u, 0.006f},
    [TEXRES_KIND_SPECULAR_COLOR] = {RGB, 0.006f},
    /* Neither texres render nor Blender 3.4's importer reads these, so no
     * renderer here can measure them: guesses kept on the safe side */
    [TEXRES_KIND_IRIDESCENCE] = {1u, 0.05f},
    [TEXRES_KIND_IRIDESCENCE_THICKNESS] = {2u, 0.05f},
    [TEXRES_KIND_ANISOTROPY] = {RGB, 0.05f},
    [TEXRES_KIND_DIFFUSE_TRANSMISSION] = {8u, 0.1f},
    [TEXRES_KIND_DIFFUSE_TRANSMISSION_COLOR] = {RGB, 0.1f},
};
/* A base colour's alpha where the material blends: coverage; and where it
 * masks under the point profile, as path tracers take a masked alpha as
 * stochastic coverage too (texres__mask_thresholded; Cycles measured:
 * GlassVaseFlowers' base colour cut alone to 180 squared costs 0.90 at
 * 320x180). Where it masks under mipmap, the renderer thresholds the alpha
 * at the cutoff, and a blurred edge
 * thresholds back to nearly the same edge: only detail finer than the cut
 * (thin cracks, wires) is lost, far less than the alpha's MSE says. Measured
 * with bench/calibrate.c (its "of it alpha" column, texres render, 320x180,
 * base colour cut 1 and 2 levels below geometric, RGB and alpha fitted
 * together): 0.07 on StainedGlassLamp's grills and stained glass, under 0.01
 * on GlassBrokenWindow's cracked glass and GlassVaseFlowers' petals. */
#define ALPHA_SENSITIVITY 0.3f
#define MASK_ALPHA_SENSITIVITY 0.05f
/* A metallic-roughness map's detail shows little under a smooth sky (a
 * step of roughness or metal changes the blur of a smooth reflection, and a
 * metal of one colour reflects about what the dielectric diffuses), and far
 * more under a delta light, whose highlight it moves. Measured with
 * bench/calibrate.c (texres render 640x360, the maps cut 1 and 2 levels
 * below geometric, converged; bench/README.md, "Twelfth pass"): under the
 * built-in sky DamagedHelmet 0.003 / 0.002, GlassHurricaneCandleHolder
 * 0.002 / 0.003, ToyCar 0.001 / 0.002, StainedGlassLamp 0.002 two levels
 * down, FlightHelmet 0.012 / 0.007 (KIND_MODEL's 0.003 is their geometric
 * mean); under Showroom's sun its 14 maps 0.033 / 0.022 on the first camera
 * (the helmet's glossy metal in the sun) and 0.006 / 0.003 on the second
 * (geometric mean of the four 0.011). So in a scene with delta lights the
 * map weighs MR_LIGHT_GAIN times its kind's sensitivity: 0.015, what every
 * scene had before. The roughness of a transmissive material (times
 * transmission squared), which blurs what is seen through it, not a sky,
 * weighs TRANSMISSIVE_ROUGHNESS_GAIN times: GlassHurricaneCandleHolder's
 * glass shares its occlusion-roughness-metallic map, which at 256 squared
 * instead of 512 cost Cycles' full render 0.36 more (320x180); texres
 * render, since its thin glass blurs by roughness, measured its target-1
 * bake at 1920x1080 0.75 for 0.89 predicted (0.31 when the glass let rays
 * straight through), at MR_LIGHT_GAIN. Since the analysis counts only the
 * texels the UVs reach (cover.c), that map's prediction is 35% lower at
 * every size (its atlas's background carried that much of its tiles'
 * detail), and the gain fitted then is 5 / 0.65. */
#define MR_LIGHT_GAIN 5.0f
#define TRANSMISSIVE_ROUGHNESS_GAIN 7.5f
/* Metallic on a transmissive material weighs 0.2 per unit of its channel's
 * MSE (times transmission squared) against KIND_MODEL's share on opaque
 * ones (0.003 over two channels): it switches the surface between clear glass
 * and an opaque mirror, a far larger step than between a dielectric and a
 * metal of one colour. Measured in Cycles on GlassBrokenWindow, whose glass
 * marks its crack edges metallic: its metallic-roughness map cut to 256
 * squared costs 1.1 where 0.043 was predicted (bench/calibrate_cycles.sh;
 * texres render shows none of it). */
#define TRANSMISSIVE_METALLIC 0.2f

/* A normal map's sensitivity falls as its material's roughness rises: a
 * rough lobe averages the normal's detail over a wide cone. Measured with
 * bench/calibrate.c (texres render, normal maps cut 1 and 2 levels below
 * geometric) against the mean roughness of the normal-mapped materials
 * (roughnessFactor x the metallic-roughness map's mean G): Showroom's
 * grills and hardware (0.2) 0.44-0.54, DamagedHelmet (0.37) 0.15-0.55,
 * FlightHelmet (0.49) 0.03-0.08, SheenChair (0.8) 0.04-0.12, ToyCar (0.27)
 * 0.03-0.12, GlassBrokenWindow's glass (0) 0.25-0.44: about 0.08 /
 * roughness. So the kind's sensitivity (KIND_MODEL's or the caller's) is
 * the one at roughness NORMAL_ROUGHNESS, scaled by NORMAL_ROUGHNESS /
 * roughness within [NORMAL_MIN_GAIN, NORMAL_MAX_GAIN]. */
#define NORMAL_ROUGHNESS 0.32f
#define NORMAL_MIN_GAIN 0.2f
#define NORMAL_MAX_GAIN 2.0f
/* Metallic makes a surface's diffuse colour black, so a blurred metallic
 * edge shows in the diffuse-colour (albedo) pass, which denoisers take as
 * their guide, as the base colour under it: in 8-bit sRGB the pass moves
 * by srgb'(v) b dm, b the base colour in linear light and v = b/2 its
 * value mid-edge, a sensitivity of ALBEDO_METALLIC_SLOPE b^0.833 per unit
 * MSE of the metallic channel. The full render hardly sees it (a metal of
 * the same colour reflects about what the dielectric diffuses: KIND_MODEL's
 * 0.0015), so the channel weighs at least ALBEDO_PASS times the pass's
 * sensitivity (scaled as the kind's sensitivity is to its default).
 * Measured in Cycles (bench/cycles_check.sh, 320x180): DamagedHelmet's
 * metallic-roughness map at 256 squared instead of 512 costs the diffuse-
 * colour pass 2.2 more and the full render 0.02. */
#define ALBEDO_METALLIC_SLOPE 0.434f
#define ALBEDO_PASS 0.25f
/* A shift of the diffuse colour where maps multiply (product.c) weighs as
 * the diffuse-colour pass sees it, per channel of its mean, times the
 * share of the texture's pixels where the pass shows it (texres__content's
 * product_share; the full render hardly sees it). Measured in Cycles
 * (bench/cycles_check.sh, 320x180): StainedGlassLamp's default bake before
 * this term (stained glass 1 level, base 2.5-3 levels down) shifts that
 * pass's mean by 4-5 levels where the glass and the gilded base are, which
 * the maps' own bands predict nothing of (the pass's MSE 3.7, the full
 * render's 0.1). */
#define PRODUCT_WEIGHT (ALBEDO_PASS / 3)

float texres_estimate_default_sensitivity(texres_kind kind)
{
    return kind >= 0 && kind < TEXRES_KIND_COUNT ? KIND_MODEL[kind].sensitivity : 0.0f;
}

/* What a material's maps are like on average: its mean roughness, its mean
 * base colour in linear light and its mean transmission (factors, which
 * the scene defaults, times their maps' means where the maps were
 * analyzed; content may be NULL). */
typedef struct material_mean {
    float roughness, base, transmission;
} material_mean;

static material_mean material_means(const texres_material_desc *d, const texres__content *content, size_t n_textures)
{
    float base[3] = {d->base_color[0], d->base_color[1], d->base_color[2]};
    material_mean mm = {.roughness = d->roughness, .transmission = fminf(fmaxf(d->transmission, 0), 1)};
    for (int s = 0; s < d->slot_count; s++) {
        int t = d->slots[s].texture;
        if (!content || t < 0 || (size_t)t >= n_textures || !content[t].d)
            continue;
        if (d->slots[s].kind == TEXRES_KIND_METALLIC_ROUGHNESS)
            mm.roughness *= content[t].mean[1];
        else if (d->slots[s].kind == TEXRES_KIND_TRANSMISSION)
            mm.transmission *= content[t].mean[0];
        else if (d->slots[s].kind == TEXRES_KIND_BASE_COLOR)
            for (int c = 0; c < 3; c++)
                base[c] *= texres__srgb_to_linear(content[t].mean[c]);
    }
    mm.base = (base[0] + base[1] + base[2]) / 3;
    return mm;
}

static float normal_gain(float roughness)
{
    return fminf(NORMAL_MAX_GAIN, fmaxf(NORMAL_MIN_GAIN, NORMAL_ROUGHNESS / fmaxf(roughness, 1e-3f)));
}

/* Delta lights (KHR_lights_punctual) make highlights that a normal map's
 * detail moves far more than the environment light that KIND_MODEL was
 * measured under: Showroom's normal maps, with its sun, measured 3.7 and
 * 1.4 times the prediction at 1 and 2 levels below geometric on its first
 * camera, 1.9 and 0.96 on its second (texres render 640x360), and about
 * the table's 0.25 with the sun removed. So a sample lit by such lights
 * weighs its normal maps' demand by 1 + s / s_env
 * (texres__light_sensitivity): s from the slope of the shaded pixel
 * against a tilt of its normal, on the 8-bit sRGB scale, under GGX (at
 * most the highlight's height over LIGHT_TILT: a tilt wider than the lobe
 * moves it no further) and Lambert, for the surface under the sample (its
 * tile's roughness, metallic and colour), the environment's share of the
 * pixel LIGHT_AMBIENT times its diffuse colour; no shadows (the pre-pass
 * traces none). LIGHT_GAIN is fitted on DamagedHelmet under a sun and
 * Showroom's second camera (docs/estimate.md, "Delta lights";
 * bench/README.md, "Ninth pass", where it reads 0.15 at 4 times the
 * table's sensitivity; "Eleventh pass"). The term adds to the map's own
 * sensitivity and scales as it does: the channel weights multiply both. */
#define LIGHT_AMBIENT 1.0f
#define LIGHT_GAIN 0.6f
#define LIGHT_TILT 0.07

static float kind_sensitivity(const texres_estimate_options *o, texres_kind k)
{
    return (o->sensitivity_set & (1u << k)) ? o->sensitivity[k] : KIND_MODEL[k].sensitivity;
}

bool texres__light_material(const texres_scene *scene, const texres__content *content, int material,
                            const texres_estimate_options *o, float *out_weight, float *out_s_env)
{
    const texres_material_desc *d = &scene->materials[material].desc;
    if (!scene->light_count || !(kind_sensitivity(o, TEXRES_KIND_NORMAL) > 0))
        return false;
    *out_weight = LIGHT_GAIN;
    *out_s_env = KIND_MODEL[TEXRES_KIND_NORMAL].sensitivity *
                 normal_gain(material_means(d, content, scene->texture_count).roughness);
    return true;
}

void texres__light_surface_make(const texres_material_desc *d, const float *mr, float base_linear,
                                texres__light_surface *out)
{
    float rough = d->roughness * (mr ? mr[1] : 1), metallic = d->metallic * (mr ? mr[2] : 1),
          b = (d->base_color[0] + d->base_color[1] + d->base_color[2]) / 3 * base_linear;
    rough = fminf(fmaxf(rough, 0.02f), 1); /* texres render's floor */
    metallic = fminf(fmaxf(metallic, 0), 1);
    out->alpha = rough * rough;
    out->f0 = 0.04f * (1 - metallic) + b * metallic;
    out->diffuse = b * (1 - metallic) * (1 - fminf(fmaxf(d->transmission, 0), 1));
}

static double srgb_slope(double v) { return v <= 0.0031308 ? 12.92 : 1.055 / 2.4 * pow(v, 1 / 2.4 - 1); }

double texres__light_sensitivity(const texres_scene *scene, const texres__light_surface *lm, double weight,
                                 const float p[3], const float n[3], const float wo[3])
{
    const double PI = 3.14159265358979323846;
    double level = lm->diffuse * LIGHT_AMBIENT, g2 = 0, a2 = (double)lm->alpha * lm->alpha;
    double cv = n[0] * wo[0] + n[1] * wo[1] + n[2] * wo[2];
    if (!(cv > 0))
        return 0;
    cv = cv > 0.05 ? cv : 0.05;
    for (size_t i = 0; i < scene->light_count; i++) {
        const texres_light_desc *L = &scene->lights[i];
        texres__v3 w;
        float dist, fall;
        if (!texres__light_towards(L, texres__v3_make(p[0], p[1], p[2]), &w, &dist, &fall))
            continue;
        double wi[3] = {w.x, w.y, w.z};
        double E = L->intensity * fall * (0.2126 * L->color[0] + 0.7152 * L->color[1] + 0.0722 * L->color[2]);
        double cl = n[0] * wi[0] + n[1] * wi[1] + n[2] * wi[2];
        if (!(E > 0) || !(cl > 0))
            continue;
        double h[3] = {wi[0] + wo[0], wi[1] + wo[1], wi[2] + wo[2]};
        double hl = sqrt(h[0] * h[0] + h[1] * h[1] + h[2] * h[2]);
        if (!(hl > 0))
            continue;
        double ch = (n[0] * h[0] + n[1] * h[1] + n[2] * h[2]) / hl,
               vh = (wo[0] * h[0] + wo[1] * h[1] + wo[2] * h[2]) / hl;
        ch = ch < 0 ? 0 : ch > 1 ? 1 : ch;
        double sh = sqrt(1 - ch * ch), k = ch * ch * (a2 - 1) + 1;
        double D = a2 / (PI * k * k), dD = 4 * a2 * (1 - a2) * ch * sh / (PI * k * k * k);
        double m = 1 - (vh > 0 ? vh : 0), F = lm->f0 + (1 - lm->f0) * m * m * m * m * m;
        double spec = E * F * D / (4 * cv), gs = E * F * dD / (4 * cv), gd = E * lm->diffuse * sqrt(1 - cl * cl) / PI;
        /* a tilt wider than the lobe moves the highlight no further than its height */
        double cap = spec / LIGHT_TILT;
        gs = gs < cap ? gs : cap;
        level += spec + E * lm->diffuse * cl / PI;
        g2 += gs * gs + gd * gd;
    }
    if (!(g2 > 0) || !(level < 1))
        return 0; /* unlit, or the pixel clamps */
    /* a unit of the map's 8-bit MSE on its three channels is 3 / 127.5^2
     * rad^2 of tilt, of which half lies along the slope */
    double slope = 255 * srgb_slope(level);
    return weight * 1.5 * slope * slope * g2 / (127.5 * 127.5);
}

/* A normal map's detail finer than the pixel does not average away as a
 * colour's does: a pixel that point-samples its texels averages the
 * shading over their normals, which widens the highlight (Toksvig's lobe:
 * alpha^2 + sigma^2, alpha = roughness^2), so the normal detail a level
 * drops changes the pixel's mean however fine it is, where the point
 * profile's bands fade it out 4^(x - 1) below the pixel. Under the point
 * profile each level's curve adds the share below times the weighted
 * energy of every band it drops, beside the sRGB bias's DC term; the share
 * falls as sigma^2 / alpha^2 does, with roughness^4, and with
 * transmission (glass shows its normal detail as refraction; most over the
 * materials using the map). Measured in Cycles (320x180): DamagedHelmet's
 * normal map (2048 squared, about 11 texels a pixel, mean roughness 0.37)
 * at 512 squared costs the full render 0.19 where the bands predicted
 * 0.012 (its target-0.1 bake, 0.254, with that map restored: 0.061). */
#define NORMAL_LOBE_SHARE 0.43f
#define NORMAL_LOBE_ROUGHNESS 0.37f
/* The same under delta lights for a metallic-roughness map's roughness (G):
 * a pixel that point-samples its texels averages a sharp highlight over
 * their roughness, and the highlight is far from linear in it, so the
 * detail a level drops moves the pixel's mean however fine it is. The
 * share falls with roughness and transmission as the normal's does.
 * Measured in Cycles (320x180, Showroom under its sun, both cameras, the
 * metallic-roughness maps alone cut at four targets; bench/README.md,
 * "Fourteenth pass"): 0.06-0.11 of MSE where the bands predicted
 * 0.0004-0.003, nearly flat in the cut (a mild cut costs most of a deep
 * one's); with the share, 0.80-1.48 of the prediction. Not under a sky:
 * DamagedHelmet's map there measures the table's 0.003-0.03. */
#define ROUGHNESS_LOBE_SHARE 7.0f

/* A metallic-roughness map cut well below what the view needs costs more
 * than its bands say, and the more so the deeper the cut: the error of a
 * fine cut lies along the map's edges (metal against dielectric, one
 * roughness against another), where a pixel straddling the edge sees its
 * two sides' errors cancel, while a deep cut turns whole regions half
 * metal. Measured one map at a time in texres render (640x360,
 * texture_cost_bench, converged from 16/64 spp; bench/README.md,
 * "Nineteenth pass"), band by band against the bands' prediction, the
 * bands whose coarser end lies 1, 2, 3 and 4 levels below the geometric
 * need: DamagedHelmet's map 1.1 (the first two together), 1.6, 3.6, 7.0;
 * ToyCar's 1.6, 2.6, 6.9, 19.6; FlightHelmet's metal parts, cut 2-4
 * levels, 3.3-9.5 in all; the base colours of the same views 1.8-2.4 at
 * every depth, no growth. So under the mipmap profile each band of such a
 * map weighs MR_DEPTH_GAIN more per level past the first below the need,
 * for at most MR_DEPTH_LEVELS levels (the deepest measured). Not under the
 * point profile, where it is not measured. */
#define MR_DEPTH_GAIN 2.2f
#define MR_DEPTH_LEVELS 4
/* The same for a normal map, whose cost grows as the cut reaches the large
 * features that shape its highlights (a panel's bevel, not its scratches).
 * Measured one map at a time as above (bench/normal_depth21.txt), band by
 * band against the prediction, 1, 2, 3 and 4 levels below the need:
 * DamagedHelmet's 0.56, 1.37, 4.9, 2.9; FlightHelmet's metal parts 1.17,
 * 4.5, 5.4; ToyCar's body 0.02, 0.18; its fabric 0.35, 0.28, 0.22;
 * FlightHelmet's rubber and wood 0.45, 0.62. From one band to the next the
 * ratio grows 2.4 times (geometric mean of the five) and then 1.5, so
 * the gain stops after two levels. */
#define NORMAL_DEPTH_LEVELS 2

void texres__depth_gain(uint32_t kinds, texres_renderer_profile profile, const texres__curve_plan *p,
                        const double density[2], float *out_gain, float out_need[2], float *out_levels)
{
    *out_gain = 1;
    *out_levels = 0;
    out_need[0] = out_need[1] = 0;
    bool mr = kinds & (1u << TEXRES_KIND_METALLIC_ROUGHNESS), normal = kinds & (1u << TEXRES_KIND_NORMAL);
    if (!(mr || normal) || profile != TEXRES_RENDERER_MIPMAP)
        return;
    *out_gain = MR_DEPTH_GAIN;
    *out_levels = mr ? MR_DEPTH_LEVELS : NORMAL_DEPTH_LEVELS;
    for (int a = 0; a < 2; a++) {
        double need = density[a] * p->gain;
        out_need[a] = need > 0 && need < p->ref[a] ? (float)log2(p->ref[a] / need) : 0;
    }
}

/* Band k of axis a's weight under c's depth gain: gain^(k - need), the
 * exponent within [0, c->depth_levels]. */
static double depth_weight(const texres__content *c, int a, int k)
{
    if (!(c->depth_gain > 1))
        return 1;
    double x = (double)k - c->depth_need[a];
    x = x < 0 ? 0 : x > c->depth_levels ? c->depth_levels : x;
    return pow(c->depth_gain, x);
}

void texres__lobe_share(const texres_scene *scene, const texres__content *content, int texture,
                        texres_renderer_profile profile, float *out_normal, float *out_roughness)
{
    float share = 0, rough_share = 0;
    for (size_t m = 0; profile == TEXRES_RENDERER_POINT && m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        for (int s = 0; s < d->slot_count; s++) {
            texres_kind k = d->slots[s].kind;
            if (d->slots[s].texture != texture ||
                !(k == TEXRES_KIND_NORMAL || (k == TEXRES_KIND_METALLIC_ROUGHNESS && scene->light_count)))
                continue;
            material_mean mm = material_means(d, content, scene->texture_count);
            /* glass shows its normal detail as refraction, not as a lobe */
            float q = NORMAL_LOBE_ROUGHNESS / fmaxf(mm.roughness, 1e-3f),
                  g = fminf(1, q * q * q * q) * (1 - mm.transmission);
            if (k == TEXRES_KIND_NORMAL)
                share = fmaxf(share, NORMAL_LOBE_SHARE * g);
            else
                rough_share = fmaxf(rough_share, ROUGHNESS_LOBE_SHARE * g);
        }
    }
    *out_normal = share;
    *out_roughness = rough_share;
}

/* How much of a map's error reaches the shader through the material's
 * factors, per channel: the factor multiplies the map's value, so its error
 * too — linearly for data (roughness, metallic), and for colour through the
 * sRGB encoding on both sides (about factor^(1/2.2) on the 8-bit scale of
 * map and picture alike). Squared: an MSE. Transmission (the material's:
 * its factor times its map's mean, material_means) makes metallic weigh
 * more (TRANSMISSIVE_METALLIC, over the kind's per-channel share), and
 * roughness (TRANSMISSIVE_ROUGHNESS_GAIN);
 * lit: a metallic-roughness map under delta lights (MR_LIGHT_GAIN). A
 * normal map's scale multiplies the tilt its error makes, an occlusion
 * map's strength the occlusion (NORMAL_SCALE_MAX: a steeper map's tilt
 * saturates as it nears the horizon). */
#define NORMAL_SCALE_MAX 2.0f

static void factor_scale(const texres_material_desc *d, const texres_texture_slot *sl, bool lit, float transmission,
                         float out[4])
{
    texres_kind kind = sl->kind;
    float st;
    const float *bc = d->base_color;
    bool bc_set = bc[0] != 0 || bc[1] != 0 || bc[2] != 0 || bc[3] != 0;
    for (int c = 0; c < 4; c++)
        out[c] = 1;
    switch (kind) {
    case TEXRES_KIND_BASE_COLOR:
        if (bc_set) {
            for (int c = 0; c < 3; c++)
                out[c] = powf(fmaxf(bc[c], 0), 2 / 2.2f);
            out[3] = bc[3] * bc[3];
        }
        break;
    case TEXRES_KIND_METALLIC_ROUGHNESS: {
        float light = lit ? MR_LIGHT_GAIN : 1, t2 = transmission * transmission;
        out[1] = d->roughness * d->roughness * fmaxf(light, TRANSMISSIVE_ROUGHNESS_GAIN * t2);
        /* a gain on the kind's share, so that the caller's sensitivity scales it too */
        float glass = TRANSMISSIVE_METALLIC / (KIND_MODEL[TEXRES_KIND_METALLIC_ROUGHNESS].sensitivity / 2);
        out[2] = d->metallic * d->metallic * fmaxf(light, glass * t2);
        break;
    }
    case TEXRES_KIND_EMISSIVE:
        for (int c = 0; c < 3; c++)
            out[c] = powf(fmaxf(d->emissive[c], 0), 2 / 2.2f);
        break;
    case TEXRES_KIND_NORMAL:
    case TEXRES_KIND_CLEARCOAT_NORMAL:
        st = fminf(fabsf(texres_slot_strength(sl)), NORMAL_SCALE_MAX);
        for (int c = 0; c < 3; c++)
            out[c] = st * st;
        break;
    case TEXRES_KIND_OCCLUSION:
        st = texres_slot_strength(sl);
        for (int c = 0; c < 4; c++)
            out[c] = st * st;
        break;
    default: break;
    }
}

void texres__channel_weights(const texres_scene *scene, const texres__content *content, int texture,
                             const texres_estimate_options *o, float out[4])
{
    /* per kind and channel, the largest weight over the materials using it */
    float w[TEXRES_KIND_COUNT][4];
    memset(w, 0, sizeof w);
    memset(out, 0, 4 * sizeof *out);
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        for (int s = 0; s < d->slot_count; s++) {
            texres_kind k = d->slots[s].kind;
            if (d->slots[s].texture != texture || k < 0 || k >= TEXRES_KIND_COUNT)
                continue;
            int n = 0;
            for (int c = 0; c < 4; c++)
                n += (KIND_MODEL[k].channels >> c) & 1;
            float sens = kind_sensitivity(o, k), f[4];
            material_mean mm = material_means(d, content, scene->texture_count);
            if (k == TEXRES_KIND_NORMAL)
                sens *= normal_gain(mm.roughness);
            factor_scale(d, &d->slots[s], scene->light_count > 0, mm.transmission, f);
            for (int c = 0; c < 4; c++)
                if ((KIND_MODEL[k].channels >> c) & 1)
                    w[k][c] = fmaxf(w[k][c], sens / (float)n * f[c]);
            if (k == TEXRES_KIND_METALLIC_ROUGHNESS && !o->no_albedo_pass)
                w[k][2] = fmaxf(w[k][2], sens / KIND_MODEL[k].sensitivity * ALBEDO_PASS * ALBEDO_METALLIC_SLOPE *
                                             powf(mm.base, 0.833f) * d->metallic * d->metallic);
            if (k == TEXRES_KIND_BASE_COLOR && d->alpha_mode != TEXRES_ALPHA_OPAQUE)
                w[k][3] = fmaxf(w[k][3], (d->alpha_mode == TEXRES_ALPHA_MASK && texres__mask_thresholded(o->renderer)
                                              ? MASK_ALPHA_SENSITIVITY
                                              : ALPHA_SENSITIVITY) *
                                             f[3]);
        }
    }
    for (int k = 0; k < TEXRES_KIND_COUNT; k++)
        for (int c = 0; c < 4; c++)
            out[c] += w[k][c];
}

bool texres__weightless(const texres_scene *scene, int texture, const texres_estimate_options *o)
{
    bool used = false;
    for (size_t m = 0; m < scene->material_count; m++) {
        const texres_material_desc *d = &scene->materials[m].desc;
        for (int s = 0; s < d->slot_count; s++) {
            texres_kind k = d->slots[s].kind;
            if (d->slots[s].texture != texture)
                continue;
            if (k < 0 || k >= TEXRES_KIND_COUNT || k == TEXRES_KIND_BASE_COLOR || k == TEXRES_KIND_METALLIC_ROUGHNESS ||
                k == TEXRES_KIND_TRANSMISSION)
                return false;
            float sens = kind_sensitivity(o, k);
            if (sens != 0)
                return false;
            used = true;
        }
    }
    return used;
}

void texres__curve_from_bands(const texres__curve_plan *p, const double band[2][TEXRES__CONTENT_MAX_BANDS][2],
                              double pixels, texres__curve *out)
{
    memset(out, 0, sizeof *out);
    out->bands = p->bands;
    out->ref[0] = p->ref[0];
    out->ref[1] = p->ref[1];
    double norm = 1.0 / (TEXRES__WEIGHT_QUANTUM * (pixels > 0 ? pixels : 1));
    for (int a = 0; a < 2; a++) {
        double cum = 0;
        for (int k = 0; k < p->bands && k < TEXRES__CONTENT_MAX_BANDS; k++) {
            cum += (band[a][k][0] + band[a][k][1]) * norm;
            out->e[a][k + 1] = cum;
        }
    }
    out->valid = true;
}

/* An 8-bit picture moves by whole levels: a pixel whose value moves by d
 * (on the 8-bit scale, |d| < 1) rounds to one level more or less in a
 * share |d| of pixels, whose fractional parts are spread evenly (by a
 * renderer's noise of the same seed, or Blender's dither), so that two
 * pictures' measured MSE is E[d^2] + E[r (1 - r)], r = frac |d|: about E|d|
 * where d is small, at most 1/4 a pixel and channel. The excess for d
 * normal with variance m: 1/6 - sum_n exp(-2 pi^2 n^2 m) / (pi n)^2 (the
 * Fourier series of r (1 - r)), m^(1/2) (2 / pi)^(1/2) - m below a
 * deviation of 0.2 (within 1e-7 of it). Measured on Showroom's first camera
 * in Cycles (320x180, its target-0.1 bake and the cap at 256, rendered to
 * 16-bit and 8-bit PNG): 0.049-0.073 of the full render's MSE, 0.073-0.112
 * of the diffuse-colour pass's (bench/README.md, "Fifteenth pass"). */
static double rounding_excess(double m)
{
    const double PI2 = 9.86960440108935861883;
    if (!(m > 0))
        return 0;
    if (m < 0.04)
        return sqrt(m) * 0.79788456080286535588 - m;
    double g = 1.0 / 6;
    for (int n = 1; n <= 4; n++)
        g -= exp(-2 * PI2 * n * n * m) / (PI2 * n * n);
    return g;
}

void texres__level_sums(const texres__curve_plan *p, const uint64_t *bandw, const texres__content *c, const float wt[4],
                        texres_renderer_profile profile, texres__level_totals *out)
{
    int bands = p->bands < TEXRES__CONTENT_MAX_BANDS ? p->bands : TEXRES__CONTENT_MAX_BANDS;
    bool dc = profile == TEXRES_RENDERER_POINT && (c->bias || c->product || c->lobe_share > 0 || c->roughness_lobe > 0);
    memset(out, 0, sizeof *out);
    double depth[2][TEXRES__CONTENT_MAX_BANDS];
    for (int a = 0; a < 2; a++)
        for (int k = 0; k < bands; k++)
            depth[a][k] = depth_weight(c, a, k);
    for (int tv = 0; tv < p->tiles[1]; tv++)
        for (int tu = 0; tu < p->tiles[0]; tu++) {
            size_t tile = (size_t)tv * (size_t)p->tiles[0] + (size_t)tu;
            const uint64_t *w = bandw + texres__bandw_index(p, tile, 0, 0, 0);
            uint64_t q = texres__seen_weight(p, w);
            size_t i0 = texres__content_bias_index(c, 0, tu, tv);
            /* the tile's mean error per pixel at level l = k + 1, both axes
             * coarser: its bands below l, and its DC terms at l */
            double band = 0, lobe = 0;
            for (int k = 0; k < bands; k++) {
                for (int a = 0; a < 2; a++)
                    for (int var = 0; var < 2; var++) {
                        uint64_t wk = w[texres__bandw_index(p, 0, a, k, var)];
                        const float *d = c->d + texres__content_index(c, k, a, var, tu, tv);
                        double detail = wt[0] * d[0] + wt[1] * d[1] + wt[2] * d[2] + wt[3] * d[3];
                        if (wk) {
                            double x = (double)wk * detail * depth[a][k];
                            out->band[a][k][var] += x;
                            out->count[a][k][var] += (double)wk;
                            band += x;
                        }
                        /* the lobes: the normal detail, or the roughness (G), of bands 0..l-1 */
                        if (q && dc && var == 0)
                            lobe += c->lobe_share * detail + c->roughness_lobe * wt[1] * d[1];
                    }
                if (!q)
                    continue;
                double e = band / (double)q;
                if (dc) {
                    size_t il = texres__content_bias_index(c, k + 1, tu, tv);
                    double shift = lobe;
                    for (int ch = 0; c->bias && ch < 4; ch++)
                        shift += wt[ch] * (double)(c->bias[il + ch] - c->bias[i0 + ch]) *
                                 (c->bias[il + ch] - c->bias[i0 + ch]);
                    for (int ch = 0; c->product && ch < 3; ch++)
                        shift += PRODUCT_WEIGHT * c->product_share *
                                 (double)(c->product[il + ch] - c->product[i0 + ch]) *
                                 (c->product[il + ch] - c->product[i0 + ch]);
                    out->dc[k + 1] += (double)q * shift;
                    e += shift;
                }
                out->round[k + 1] += (double)q * rounding_excess(e);
            }
            out->seen += (double)q;
        }
}

void texres__curve_make(const texres__curve_plan *p, const texres__level_totals *t, double pixels, texres__curve *out)
{
    texres__curve_from_bands(p, (const double(*)[TEXRES__CONTENT_MAX_BANDS][2])t->band, pixels, out);
    double norm = 1.0 / (TEXRES__WEIGHT_QUANTUM * (pixels > 0 ? pixels : 1));
    for (int l = 1; l <= p->bands && l <= TEXRES__CONTENT_MAX_BANDS; l++) {
        out->dc[l] = t->dc[l] * norm;
        out->round[l] = t->round[l] * norm;
    }
}

static uint64_t item_bytes(const texres__choice *it, int l, int steps)
{
    return (uint64_t)texres__step_side(it->ref[0], l, steps) * (uint64_t)texres__step_side(it->ref[1], l, steps) *
           (uint64_t)it->bytes_per_texel;
}

static double item_error(const texres__choice *it, int l, int steps)
{
    return it->curve ? texres__curve_error(it->curve, (double)l / steps, (double)l / steps) : 0;
}

/* The next level's cost of item it: false when it cannot move. */
static bool item_move(const texres__choice *it, int steps, double *out_de, uint64_t *out_db)
{
    if (!it->curve || it->blocked || it->level >= it->max_level)
        return false;
    *out_de = item_error(it, it->level + 1, steps) - item_error(it, it->level, steps);
    uint64_t b0 = item_bytes(it, it->level, steps), b1 = item_bytes(it, it->level + 1, steps);
    if (b1 >= b0)
        return false;
    *out_db = b0 - b1;
    return true;
}

bool texres__choose_levels(texres__choice *items, size_t n, int steps, texres_size_mode mode, double target,
                           uint64_t budget)
{
    double err = 0;
    uint64_t bytes = 0;
    for (size_t i = 0; i < n; i++) {
        err += item_error(&items[i], items[i].level, steps);
        bytes += item_bytes(&items[i], items[i].level, steps);
        items[i].blocked = false;
    }
    for (;;) {
        if (mode == TEXRES_SIZE_BUDGET && bytes <= budget)
            return true;
        size_t best = n;
        double best_ratio = INFINITY, best_de = 0;
        uint64_t best_db = 0;
        for (size_t i = 0; i < n; i++) {
            double de;
            uint64_t db;
            if (!item_move(&items[i], steps, &de, &db))
                continue;
            if (de < 0)
                de = 0; /* float noise on a flat curve */
            double ratio = de / (double)db;
            if (ratio < best_ratio) {
                best_ratio = ratio;
                best = i;
                best_de = de;
                best_db = db;
            }
        }
        if (best == n)
            return mode != TEXRES_SIZE_BUDGET;
        if (mode == TEXRES_SIZE_TARGET_MSE && err + best_de > target) {
            /* the cheapest step overshoots; another item's may still fit */
            items[best].blocked = true;
            continue;
        }
        items[best].level++;
        err += best_de;
        bytes -= best_db;
    }
}
