/* Shared by the fuzz targets (fuzz/README.md): a quiet context with small
 * limits, and a private folder for the files a target must hand the
 * library by name. Each target defines LLVMFuzzerTestOneInput; targets that
 * read scenes by path also define fuzz_run_file, which the replay runner
 * (replay.c) calls on real files so a glTF keeps its .bin and images. */
#ifndef TEXRES_FUZZ_H
#define TEXRES_FUZZ_H

#include "texres/texres.h"

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);
/* Optional: runs the target on a file in place; 0 always (findings abort). */
int fuzz_run_file(const char *path);

/* A context for one input: one thread, no log output, limits small enough
 * that a run stays far below libFuzzer's memory limit (2 GiB). */
texres_context *fuzz_context(void);
/* The same, with images cut short accepted (allow_truncated) when non-zero. */
texres_context *fuzz_context_truncated(int allow_truncated);
/* A private folder (mode 0700) made once per process, removed at exit. */
const char *fuzz_dir(void);
/* The content-analysis cache of the run, inside fuzz_dir(): unchanged
 * images are analyzed once, fuzzed ones never reach the user's cache. */
const char *fuzz_cache_dir(void);
/* Writes data to fuzz_dir()/name; returns the path (static) or NULL. */
const char *fuzz_write(const char *name, const uint8_t *data, size_t size);
/* Removes dir and everything in it. */
void fuzz_remove_tree(const char *dir);
/* A small geometric estimate of a loaded scene (64x36 final, full pre-pass), its
 * results read back and its report written and removed; *out_est (if not
 * NULL) keeps the estimate for the caller to release. */
void fuzz_estimate(texres_scene *scene, texres_estimate **out_est);
/* Loads the scene file at path (any format texres reads) and runs
 * fuzz_estimate on it; 0 (failures are expected outcomes). */
int fuzz_load_estimate(const char *path);

#endif
