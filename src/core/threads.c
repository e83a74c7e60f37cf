/* Parallel loops over independent work items (tiles). Items are handed out
 * by an atomic counter, so which thread runs an item never changes its
 * result: callers keep per-item or per-worker state and merge in item order. */
#include "core.h"

#include <pthread.h>
#include <stdatomic.h>

typedef struct pool_job {
    texres__task_fn fn;
    void *user;
    int count;
    atomic_int next;
    atomic_int done;
    atomic_int cancel;
} pool_job;

typedef struct pool_worker {
    pool_job *job;
    int index;
} pool_worker;

static void run_items(pool_job *job, int worker)
{
    for (;;) {
        if (atomic_load(&job->cancel))
            return;
        int i = atomic_fetch_add(&job->next, 1);
        if (i >= job->count)
            return;
        job->fn(job->user, i, worker);
        atomic_fetch_add(&job->done, 1);
    }
}

static void *worker_main(void *arg)
{
    pool_worker *w = arg;
    run_items(w->job, w->index);
    return NULL;
}

int texres__parallel_for(texres_context *ctx, int count, texres__task_fn fn, void *user, const char *stage)
{
    return texres__parallel_for_n(ctx, count, ctx->threads, fn, user, stage);
}

int texres__parallel_for_n(texres_context *ctx, int count, int threads, texres__task_fn fn, void *user,
                           const char *stage)
{
    if (count <= 0)
        return 0;
    if (threads < 1 || threads > ctx->threads)
        threads = ctx->threads;
    pool_job job = {.fn = fn, .user = user, .count = count};
    atomic_init(&job.next, 0);
    atomic_init(&job.done, 0);
    atomic_init(&job.cancel, 0);

    int nthreads = threads < count ? threads : count;
    pthread_t tids[256];
    pool_worker workers[256];
    int started = 0;
    for (int t = 1; t < nthreads; t++) {
        workers[t].job = &job;
        workers[t].index = t;
        if (pthread_create(&tids[t], NULL, worker_main, &workers[t]) != 0)
            break; /* fewer threads: the work still gets done */
        started = t;
    }
    /* The calling thread works too and, between items, reports progress. */
    for (;;) {
        if (atomic_load(&job.cancel))
            break;
        int i = atomic_fetch_add(&job.next, 1);
        if (i >= count)
            break;
        fn(user, i, 0);
        int d = atomic_fetch_add(&job.done, 1) + 1;
        if (texres__progress(ctx, stage, (uint64_t)d, (uint64_t)count))
            atomic_store(&job.cancel, 1);
    }
    for (int t = 1; t <= started; t++)
        pthread_join(tids[t], NULL);
    int cancelled = atomic_load(&job.cancel);
    if (!cancelled)
        texres__progress(ctx, stage, (uint64_t)count, (uint64_t)count);
    return cancelled;
}
