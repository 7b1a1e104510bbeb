/*
 * ppc PostgreSQL layer: batch reverse geocoding. _ppc_locate_xy(map, xs,
 * ys) answers many points in one call with the core's region locator
 * (src/core/locate.h) instead of one GiST search per point.
 *
 * The locator of the last map used stays in the backend: it is rebuilt only
 * when the map's row in ppc.map is another one (xmin and ctid change when a
 * map is rebuilt or dropped), as seen by the calling statement's snapshot.
 * Its memory (about 60 bytes per region vertex) is given back when another
 * map is asked for or the backend exits.
 */
#include "ppc_pg.h"

#include "catalog/pg_type.h"
#include "executor/spi.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/memutils.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_locate_xy);

#define PPC_BATCH 1000

/* The cached locator: owned by no memory context; freed explicitly. */
static ppc_ctx *cache_ctx = NULL;
static MemoryContext cache_mcxt = NULL; /* postcodes and the key */
static char *cache_key = NULL;          /* map name, xmin, ctid */
static char **cache_postcode = NULL;    /* by region id; NULL: none */
static int32 cache_max_id = 0;

static void cache_drop(void) {
  if (cache_ctx) ppc_ctx_free(cache_ctx);
  cache_ctx = NULL;
  if (cache_mcxt) MemoryContextDelete(cache_mcxt);
  cache_mcxt = NULL;
  cache_key = NULL;
  cache_postcode = NULL;
  cache_max_id = 0;
}

/* The identity of the map's current row, or NULL when there is no map of
 * that name. Runs inside SPI. */
static char *map_key(const char *map_name) {
  Oid argtypes[1] = {TEXTOID};
  Datum values[1];
  values[0] = CStringGetTextDatum(map_name);
  if (SPI_execute_with_args("SELECT xmin::text || '/' || ctid::text FROM ppc.map WHERE name = $1", 1, argtypes,
                            values, NULL, true, 1) != SPI_OK_SELECT)
    elog(ERROR, "ppc: reading ppc.map failed");
  if (SPI_processed == 0) return NULL;
  return psprintf("%s/%s", map_name, SPI_getvalue(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1));
}

/* Reads the map's regions into the core context and their postcodes into
 * mcxt (postcode[region_id]). Runs inside SPI. */
typedef struct RegionsRead {
  char **postcode;
  int32 max_id;
  uint64 n;
} RegionsRead;

static void read_regions(PpcHandle *h, MemoryContext mcxt, const char *map_name, RegionsRead *out) {
  Oid argtypes[1] = {TEXTOID};
  Datum values[1];
  SPIPlanPtr plan;
  Portal portal;
  MemoryContext batch, old;
  int32 capacity = 0;

  batch = AllocSetContextCreate(CurrentMemoryContext, "ppc locator batch", ALLOCSET_DEFAULT_SIZES);
  values[0] = CStringGetTextDatum(map_name);
  plan = SPI_prepare("SELECT region_id, postcode, ST_AsBinary(geom) FROM ppc.map_region WHERE map = $1", 1, argtypes);
  if (plan == NULL) elog(ERROR, "ppc: SPI_prepare failed: %s", SPI_result_code_string(SPI_result));
  portal = SPI_cursor_open(NULL, plan, values, NULL, true);
  for (;;) {
    uint64 i;
    SPI_cursor_fetch(portal, true, PPC_BATCH);
    if (SPI_processed == 0) break;
    old = MemoryContextSwitchTo(batch); /* detoasted geometries, per batch */
    for (i = 0; i < SPI_processed; ++i) {
      HeapTuple tup = SPI_tuptable->vals[i];
      TupleDesc td = SPI_tuptable->tupdesc;
      bool isnull, pc_null;
      int32 id = DatumGetInt32(SPI_getbinval(tup, td, 1, &isnull));
      Datum pc = SPI_getbinval(tup, td, 2, &pc_null);
      Datum g = SPI_getbinval(tup, td, 3, &isnull);
      bytea *wkb;
      char ref[32];
      if (isnull) continue;
      wkb = DatumGetByteaPP(g);
      snprintf(ref, sizeof ref, "%d", id);
      PPC_CALL(h, ppc_locator_add_region(h->ctx, id, (const uint8_t *)VARDATA_ANY(wkb), VARSIZE_ANY_EXHDR(wkb), ref),
               "ppc.map_region");
      if (id >= capacity) {
        int32 want = Max(id + 1, capacity * 2 + 16);
        char **grown = MemoryContextAllocZero(mcxt, want * sizeof(char *));
        if (out->postcode) memcpy(grown, out->postcode, capacity * sizeof(char *));
        out->postcode = grown;
        capacity = want;
      }
      if (!pc_null) out->postcode[id] = MemoryContextStrdup(mcxt, TextDatumGetCString(pc));
      out->max_id = Max(out->max_id, id);
      ++out->n;
    }
    MemoryContextSwitchTo(old);
    MemoryContextReset(batch);
    SPI_freetuptable(SPI_tuptable);
    CHECK_FOR_INTERRUPTS();
  }
  SPI_cursor_close(portal);
  MemoryContextDelete(batch);
}

/* Builds the locator of a map into the cache. Runs inside SPI. */
static void cache_build(const char *map_name, const char *key) {
  PpcHandle *h;
  MemoryContext mcxt;
  RegionsRead r = {NULL, 0, 0};

  cache_drop();
  /* The core context stays in the handle (freed by its memory context
   * callback if anything below fails) until it is complete. */
  h = ppc_handle_new(0.001);
  mcxt = AllocSetContextCreate(TopMemoryContext, "ppc locator cache", ALLOCSET_DEFAULT_SIZES);
  PG_TRY();
  {
    read_regions(h, mcxt, map_name, &r);
    PPC_CALL(h, ppc_locator_build(h->ctx), NULL);
  }
  PG_CATCH();
  {
    MemoryContextDelete(mcxt);
    PG_RE_THROW();
  }
  PG_END_TRY();
  /* complete: the cache takes the core context over from the handle */
  cache_ctx = h->ctx;
  h->ctx = NULL;
  cache_mcxt = mcxt;
  cache_key = MemoryContextStrdup(mcxt, key);
  cache_postcode = r.postcode;
  cache_max_id = r.max_id;
  {
    size_t edges, cells, uniform, bytes;
    ppc_locator_stats(cache_ctx, &edges, &cells, &uniform, &bytes);
    elog(DEBUG1, "ppc: locator of map \"%s\": " UINT64_FORMAT " regions, %zu edges, %zu cells (%zu without edges), %zu kB",
         map_name, r.n, edges, cells, uniform, bytes / 1024);
  }
}

Datum ppc_locate_xy(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  char *map_name, *key;
  ArrayType *ax, *ay;
  Datum *xs, *ys;
  bool *xnull, *ynull;
  int nx, ny, i;

  InitMaterializedSRF(fcinfo, 0);
  if (PG_ARGISNULL(0))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: map_name must not be NULL")));
  if (PG_ARGISNULL(1) || PG_ARGISNULL(2))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: the coordinate arrays must not be NULL")));
  map_name = text_to_cstring(PG_GETARG_TEXT_PP(0));
  ax = PG_GETARG_ARRAYTYPE_P(1);
  ay = PG_GETARG_ARRAYTYPE_P(2);
  if (ARR_NDIM(ax) > 1 || ARR_NDIM(ay) > 1)
    ereport(ERROR, (errcode(ERRCODE_ARRAY_SUBSCRIPT_ERROR), errmsg("ppc: the coordinate arrays must be one-dimensional")));
  deconstruct_array(ax, FLOAT8OID, 8, FLOAT8PASSBYVAL, TYPALIGN_DOUBLE, &xs, &xnull, &nx);
  deconstruct_array(ay, FLOAT8OID, 8, FLOAT8PASSBYVAL, TYPALIGN_DOUBLE, &ys, &ynull, &ny);
  if (nx != ny)
    ereport(ERROR, (errcode(ERRCODE_ARRAY_SUBSCRIPT_ERROR),
                    errmsg("ppc: %d x coordinates but %d y coordinates", nx, ny)));

  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  key = map_key(map_name);
  if (key == NULL)
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_OBJECT), errmsg("ppc: there is no map \"%s\"", map_name),
                    errhint("Build one with ppc_build_map(edges, parcels, map_name => ...); stored maps are in ppc.map.")));
  if (cache_ctx == NULL || cache_key == NULL || strcmp(cache_key, key) != 0) cache_build(map_name, key);
  SPI_finish();

  for (i = 0; i < nx; ++i) {
    Datum values[3];
    bool nulls[3] = {false, true, true};
    if ((i & 4095) == 0) CHECK_FOR_INTERRUPTS();
    values[0] = Int32GetDatum(i + 1);
    if (!xnull[i] && !ynull[i]) {
      int32 r = ppc_locator_find(cache_ctx, DatumGetFloat8(xs[i]), DatumGetFloat8(ys[i]));
      if (r < 0) {
        cache_drop();
        ereport(ERROR, (errcode(ERRCODE_INTERNAL_ERROR), errmsg("ppc: internal error in the region locator"),
                        errhint("Please report this with the map and the point.")));
      }
      if (r > 0) {
        values[2] = Int32GetDatum(r), nulls[2] = false;
        if (r <= cache_max_id && cache_postcode[r]) values[1] = CStringGetTextDatum(cache_postcode[r]), nulls[1] = false;
      }
    }
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  return (Datum)0;
}
