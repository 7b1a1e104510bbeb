/*
 * ppc PostgreSQL layer: module magic, GUCs, the core context handle, the
 * callbacks given to the core, and error reporting.
 */
#include "ppc_pg.h"

#include <limits.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "catalog/pg_type.h"
#include "nodes/value.h"
#include "parser/parse_func.h"
#include "miscadmin.h"
#include "storage/ipc.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/guc.h"
#include "utils/lsyscache.h"
#include "utils/memutils.h"

PG_MODULE_MAGIC;

bool ppc_report_timings = true;
static int ppc_max_memory_kb = 4 * 1024 * 1024; /* 4 GB */

PGDLLEXPORT void _PG_init(void);
static void ppc_at_exit(int code, Datum arg);

void _PG_init(void) {
  DefineCustomBoolVariable("ppc.report_timings", "Progress notices of ppc carry elapsed seconds.",
                           "Turn off for reproducible output, e.g. in regression tests.", &ppc_report_timings, true,
                           PGC_USERSET, 0, NULL, NULL, NULL);
  DefineCustomIntVariable("ppc.max_memory", "Memory one ppc call may allocate before it stops with an ERROR.",
                          "The growth of the backend's private resident memory (RssAnon: CGAL, GMP and palloc "
                          "together) since the call started, checked every 10 ms; 0 means no limit. A build "
                          "needs about 4 kB per parcel from 100,000 parcels up (docs/performance.md).",
                          &ppc_max_memory_kb, 4 * 1024 * 1024, 0, INT_MAX, PGC_USERSET, GUC_UNIT_KB, NULL, NULL,
                          NULL);
  MarkGUCPrefixReserved("ppc");
  on_proc_exit(ppc_at_exit, (Datum)0);
}

/* Called from inside C++ frames: must not longjmp. Reading the flags is
 * all; CHECK_FOR_INTERRUPTS() runs after the core has returned. */
static int ppc_interrupted(void *arg) {
  (void)arg;
  return QueryCancelPending || ProcDiePending;
}

/* Called from inside C++ frames: an error while sending the NOTICE is
 * caught here and dropped, it never unwinds through C++. Interrupts are
 * held meanwhile: errfinish() runs CHECK_FOR_INTERRUPTS() after a NOTICE,
 * which would turn a pending cancel or statement timeout into an ERROR that
 * we then drop, losing the cancel; held, the flag stays set and the core's
 * next poll sees it. */
static void ppc_progress(void *arg, const char *line) {
  MemoryContext old = CurrentMemoryContext;
  uint32 holdoff = InterruptHoldoffCount;
  HOLD_INTERRUPTS();
  PG_TRY();
  {
    ereport(arg ? DEBUG1 : NOTICE, (errmsg("ppc: %s", line)));
  }
  PG_CATCH();
  {
    MemoryContextSwitchTo(old);
    FlushErrorState();
  }
  PG_END_TRY();
  InterruptHoldoffCount = holdoff;
}

/* The error path (this callback runs when the call's memory context is
 * reset by an ERROR; ppc_fail calls it before its ereport): the C++ objects
 * are freed by a thread of the core's (ppc_ctx_discard), so that a cancel
 * or statement_timeout returns without waiting for the free, which grows
 * with the build (0.5 s at 60,000 parcels). The normal end frees in line. */
static void ppc_handle_reset(void *arg) {
  PpcHandle *h = (PpcHandle *)arg;
  if (h->ctx) {
    ppc_ctx_discard(h->ctx);
    h->ctx = NULL;
  }
}

/* The last discarded context is freed before the backend exits. */
static void ppc_at_exit(int code, Datum arg) {
  (void)code;
  (void)arg;
  ppc_ctx_reap();
}

/* glibc's fastbins and the core's frees. glibc keeps freed chunks of up to
 * 128 bytes in "fastbins" and coalesces them only at the next large
 * malloc; the core frees an arrangement of tens of millions of such chunks
 * at the end of M4, and the first palloc block of the storing that follows
 * paid for all of them: 9 s of a 39.7 s storing at 1M parcels
 * (malloc_consolidate and unlink_chunk walking the heap in random order),
 * and the fragmented heap slowed every later malloc of the storing. With
 * fastbins off, a free coalesces at once, while its chunk is still in
 * cache (tcache still takes the first 7 chunks of each size): storing the
 * 1M map took 25.3-27.0 s instead of 33.0 s; the arrangement's free, now
 * paying for its own coalescing, grew from 8.0 s to 9.8-12.7 s, and the
 * whole call did not get slower (docs/performance.md). Fastbins are off from the first core context of a
 * transaction to its end (commit or abort), then back at glibc's default
 * (a server started with GLIBC_TUNABLES=glibc.malloc.mxfast=N gets the
 * default back, not N). */
#ifdef __GLIBC__
static bool fastbins_off = false;

static void fastbins_at_xact_end(XactEvent event, void *arg) {
  (void)arg;
  if (ppc_xact_event_ends(event) && fastbins_off) {
    (void)mallopt(M_MXFAST, (int)(64 * sizeof(size_t) / 4)); /* glibc's DEFAULT_MXFAST */
    fastbins_off = false;
  }
}
#endif

static void fastbins_off_until_xact_end(void) {
#ifdef __GLIBC__
  static bool registered = false;
  if (fastbins_off) return;
  if (!registered) {
    RegisterXactCallback(fastbins_at_xact_end, NULL);
    registered = true;
  }
  if (mallopt(M_MXFAST, 0) == 1) fastbins_off = true;
#endif
}

PpcHandle *ppc_handle_new(double snap) {
  PpcHandle *h;
  fastbins_off_until_xact_end();
  h = palloc0(sizeof(PpcHandle));
  h->ctx = ppc_ctx_new(snap, ppc_report_timings);
  if (h->ctx == NULL) ereport(ERROR, (errcode(ERRCODE_OUT_OF_MEMORY), errmsg("ppc: out of memory")));
  h->cb.func = ppc_handle_reset;
  h->cb.arg = h;
  MemoryContextRegisterResetCallback(CurrentMemoryContext, &h->cb);
  ppc_ctx_set_callbacks(h->ctx, ppc_interrupted, ppc_progress, NULL);
  ppc_ctx_set_memory_limit(h->ctx, (int64_t)ppc_max_memory_kb * 1024);
  return h;
}

void ppc_handle_quiet(PpcHandle *h) { ppc_ctx_set_callbacks(h->ctx, ppc_interrupted, ppc_progress, h); }

void ppc_handle_free(PpcHandle *h) {
  if (h->ctx) {
    ppc_ctx_free(h->ctx);
    h->ctx = NULL;
  }
}

void ppc_fail(PpcHandle *h, int status, const char *context) {
  char *msg = pstrdup(ppc_ctx_error(h->ctx));
  char *hint = pstrdup(ppc_ctx_hint(h->ctx));
  ppc_handle_reset(h); /* no C++ object of ours is left in this thread before ereport */
  switch (status) {
    case PPC_ECANCEL:
      CHECK_FOR_INTERRUPTS();
      ereport(ERROR, (errcode(ERRCODE_QUERY_CANCELED), errmsg("ppc: canceling statement due to user request")));
      break;
    case PPC_ENOMEM:
      ereport(ERROR, (errcode(ERRCODE_OUT_OF_MEMORY), errmsg("ppc: out of memory"),
                      errhint("Build the map per partition (e.g. per cadastral municipality).")));
      break;
    case PPC_EMEMLIMIT:
      ereport(ERROR, (errcode(ERRCODE_OUT_OF_MEMORY), errmsg("ppc: %s", msg),
                      errdetail("The ceiling is ppc.max_memory = %d MB.", ppc_max_memory_kb / 1024),
                      errhint("Raise ppc.max_memory (SET ppc.max_memory = '8GB'), or build the map per partition "
                              "(e.g. per cadastral municipality).")));
      break;
    case PPC_EINPUT:
      ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                      context ? errmsg("ppc: %s: %s", context, msg) : errmsg("ppc: %s", msg),
                      hint[0] ? errhint("%s", hint) : 0));
      break;
    default:
      ereport(ERROR, (errcode(ERRCODE_INTERNAL_ERROR), errmsg("ppc: internal error: %s", msg),
                      errhint("Please report this with the input that causes it.")));
  }
  pg_unreachable();
}

void ppc_debug_stats(PpcHandle *h) {
  size_t i, n = ppc_stat_count(h->ctx);
  for (i = 0; i < n; ++i) {
    const char *name;
    double v;
    ppc_stat_get(h->ctx, i, &name, &v);
    elog(DEBUG1, "ppc stat %s = %g", name, v);
  }
}

bytea *ppc_bytea(const uint8_t *p, size_t n) {
  bytea *b = palloc(VARHDRSZ + n);
  SET_VARSIZE(b, VARHDRSZ + n);
  memcpy(VARDATA(b), p, n);
  return b;
}

Datum ppc_text_array(const char *const *items, int n) {
  Datum *d = palloc(sizeof(Datum) * (n > 0 ? n : 1));
  int i;
  for (i = 0; i < n; ++i) d[i] = CStringGetTextDatum(items[i]);
  return PointerGetDatum(construct_array(d, n, TEXTOID, -1, false, TYPALIGN_INT));
}

void ppc_run_pipeline(PpcHandle *h, ppc_pipeline *p) {
  int more = 1;
  while (more) {
    const char *step;
    PPC_CALL(h, ppc_pipeline_step(h->ctx, p, &more, &step), NULL);
    if (step) elog(DEBUG1, "ppc: step %s done", step);
    CHECK_FOR_INTERRUPTS();
  }
  ppc_debug_stats(h);
}

PpcHandle *ppc_run_build(PpcInputArgs *a, ppc_pipeline *p) {
  PpcHandle *h = ppc_handle_new(a->snap);
  ppc_read_input(h, a);
  ppc_run_pipeline(h, p);
  return h;
}

void ppc_geom_out_init(PpcGeomOut *g) {
  Oid argtypes[1] = {BYTEAOID};
  List *name = list_make2(makeString(get_namespace_name(ppc_postgis_namespace())), makeString("st_geomfromewkb"));
  Oid fn = LookupFuncName(name, 1, argtypes, false);
  fmgr_info(fn, &g->fn);
}

