/* The per-texture table of an estimate, shared by estimate and bake: the
 * memory columns are the paper's Table 1 (original and chosen bytes, ratio,
 * per texture and in total). Uses only the public API. */
#include "cli.h"

#include <stdio.h>
#include <string.h>

static void human_bytes(uint64_t b, char *out, size_t n)
{
    if (b >= (1ull << 30))
        snprintf(out, n, "%.2f GiB", b / 1073741824.0);
    else if (b >= (1ull << 20))
        snprintf(out, n, "%.1f MiB", b / 1048576.0);
    else
        snprintf(out, n, "%.1f KiB", b / 1024.0);
}

static const char *base_name(const char *s)
{
    if (!s)
        return "";
    const char *b = strrchr(s, '/');
    return b ? b + 1 : s;
}

void cli_print_table(const texres_estimate *est)
{
    int n = texres_estimate_texture_count(est);
    texres_estimate_stats st;
    texres_estimate_get_stats(est, &st);
    printf("render %dx%d, pre-pass %dx%d (%s, %s), %d view%s, %llu rays\n", st.render_width, st.render_height,
           st.prepass_width, st.prepass_height, st.method == TEXRES_METHOD_RASTER ? "raster" : "raytrace",
           st.filter == TEXRES_FILTER_ISOTROPIC ? "isotropic" : "anisotropic", st.views, st.views == 1 ? "" : "s",
           (unsigned long long)st.rays);
    const texres_estimate_options *o = &st.options;
    char mode[96];
    if (o->size_mode == TEXRES_SIZE_TARGET_MSE)
        snprintf(mode, sizeof mode, "target MSE %g", o->target_mse);
    else if (o->size_mode == TEXRES_SIZE_BUDGET)
        snprintf(mode, sizeof mode, "budget %.1f MiB", o->budget_bytes / 1048576.0);
    else if (o->size_mode == TEXRES_SIZE_CAP)
        snprintf(mode, sizeof mode, "cap %d", o->cap);
    else
        snprintf(mode, sizeof mode, "%s", texres_size_mode_name(o->size_mode));
    printf("sizes: %s, renderer %s; %d textures analyzed (%d from the cache)\n", mode,
           o->renderer == TEXRES_RENDERER_POINT ? "point" : "mipmap", st.analyzed, st.cache_hits);
    printf("%4s  %-32s %-24s %11s %11s %11s %10s %10s %7s %8s\n", "id", "texture", "kinds", "original", "geometric",
           "chosen", "before", "after", "ratio", "pred.MSE");
    int seen = 0;
    for (int i = 0; i < n; i++) {
        texres_texture_result r;
        texres_estimate_get(est, i, &r);
        char kinds[128] = "";
        for (int k = 0; k < TEXRES_KIND_COUNT; k++)
            if (r.kinds & (1u << k)) {
                if (*kinds)
                    strncat(kinds, ",", sizeof kinds - strlen(kinds) - 1);
                strncat(kinds, texres_kind_name((texres_kind)k), sizeof kinds - strlen(kinds) - 1);
            }
        if (!*kinds)
            strcpy(kinds, "-");
        if (strlen(kinds) > 24)
            strcpy(kinds + 21, "...");
        char name[40];
        const char *bn = base_name(r.name);
        if (strlen(bn) > 32)
            snprintf(name, sizeof name, "...%s", bn + strlen(bn) - 29);
        else
            snprintf(name, sizeof name, "%s", bn);
        char orig[24], geom[24], chosen[24], before[16], after[16], mse[16];
        if (r.original[0] > 0)
            snprintf(orig, sizeof orig, "%dx%d", r.original[0], r.original[1]);
        else
            strcpy(orig, "?");
        snprintf(chosen, sizeof chosen, "%dx%d", r.chosen[0], r.chosen[1]);
        /* '!': the view resolves more than the texture has */
        snprintf(geom, sizeof geom, "%s%dx%d", r.under_need ? "!" : "", r.geometric[0], r.geometric[1]);
        if (r.predicted_mse >= 0)
            snprintf(mse, sizeof mse, "%.3f", r.predicted_mse);
        else
            strcpy(mse, "-");
        human_bytes(r.bytes_original, before, sizeof before);
        human_bytes(r.bytes_chosen, after, sizeof after);
        char ratio[16];
        if (r.bytes_chosen)
            snprintf(ratio, sizeof ratio, "%.1fx", (double)r.bytes_original / (double)r.bytes_chosen);
        else
            strcpy(ratio, "-");
        printf("%4d  %-32s %-24s %11s %11s %11s %10s %10s %7s %8s%s\n", i, name, kinds, orig, geom, chosen, before,
               after, ratio, mse, r.seen ? "" : "  unseen");
        seen += r.seen;
    }
    char before[16], after[16], label[64];
    human_bytes(st.bytes_original, before, sizeof before);
    human_bytes(st.bytes_chosen, after, sizeof after);
    snprintf(label, sizeof label, "total: %d textures, %d seen, %d need more than they have (!)", n, seen,
             st.under_need);
    char total_mse[16] = "-";
    if (st.analyzed)
        snprintf(total_mse, sizeof total_mse, "%.3f", st.predicted_mse);
    printf("%4s  %-93s %10s %10s %6.1fx %8s\n", "", label, before, after,
           st.bytes_chosen ? (double)st.bytes_original / (double)st.bytes_chosen : 0.0, total_mse);
    int nv = texres_estimate_view_count(est);
    if (nv < 2)
        return;
    /* each view's own memory against the memory that serves them all */
    uint64_t most = 0, most_geo = 0;
    int shown = 0;
    for (int v = 0; v < nv; v++) {
        texres_view_result vr;
        texres_estimate_get_view(est, v, &vr);
        most = vr.bytes_chosen > most ? vr.bytes_chosen : most;
        most_geo = vr.bytes_geometric > most_geo ? vr.bytes_geometric : most_geo;
        if (nv <= 12 || v < 4 || v >= nv - 2) {
            char a[32], g[32], cam[16] = "-";
            human_bytes(vr.bytes_chosen, a, sizeof a);
            human_bytes(vr.bytes_geometric, g, sizeof g);
            if (vr.camera >= 0)
                snprintf(cam, sizeof cam, "%d", vr.camera);
            printf("view %4d  camera %-4s eye %8.2f %8.2f %8.2f  alone: %10s (geometric %10s)\n", v, cam,
                   (double)vr.eye[0], (double)vr.eye[1], (double)vr.eye[2], a, g);
            shown++;
        } else if (v == 4) {
            printf("  ...\n");
        }
    }
    char m[32], mg[32];
    human_bytes(most, m, sizeof m);
    human_bytes(most_geo, mg, sizeof mg);
    printf("%d views: the largest view alone %s (geometric %s), all views %s\n", nv, m, mg, after);
}
