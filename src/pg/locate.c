/*
 * ppc PostgreSQL layer: batch reverse geocoding. _ppc_locate_xy(map, xs,
 * ys) answers many points in one call with the core's region locator
 * (src/core/locate.h) instead of one GiST search per point.
 *
 * The locator of the last map used stays in the backend: it is rebuilt only
 * when the map's row in ppc.map is another one (xmin and ctid change when a
 * map is rebuilt or dropped, and when any row of ppc.map_region is written
 * other than by ppc itself: the trigger ppc_region_rows_changed below then
 * updates the map's row), as seen by the calling statement's snapshot.
 * Its memory (about 60 bytes per region vertex) is given back when another
 * map is asked for or the backend exits.
 *
 * Region rows are read as untrusted input: a stored map can be written by
 * hand. Ids, SRIDs and postcodes are checked here, rings and coordinates in
 * the core (src/core/locate.cpp); postcodes are looked up by a binary
 * search over the ids, never by indexing with an id.
 */
#include "ppc_pg.h"

#include "catalog/pg_type.h"
#include "commands/trigger.h"
#include "utils/datum.h"
#include "executor/spi.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/memutils.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_locate_xy);
PPC_FUNCTION(ppc_region_rows_changed);

#define PPC_BATCH 1000

/* The cached locator: owned by no memory context; freed explicitly. */
static ppc_ctx *cache_ctx = NULL;
static MemoryContext cache_mcxt = NULL; /* postcodes and the key */
static char *cache_key = NULL;          /* map name, xmin, ctid */
/* The regions' ids in ascending order and their postcodes (NULL: none). */
typedef struct RegionCode {
  int32 id;
  char *postcode;
} RegionCode;
static RegionCode *cache_codes = NULL;
static uint64 cache_n = 0;

static void cache_drop(void) {
  if (cache_ctx) ppc_ctx_free(cache_ctx);
  cache_ctx = NULL;
  if (cache_mcxt) MemoryContextDelete(cache_mcxt);
  cache_mcxt = NULL;
  cache_key = NULL;
  cache_codes = NULL;
  cache_n = 0;
}

static int region_code_cmp(const void *a, const void *b) {
  int32 x = ((const RegionCode *)a)->id, y = ((const RegionCode *)b)->id;
  return x < y ? -1 : x > y;
}

/* The postcode of region id (NULL: none or no such region). */
static const char *postcode_of(int32 id) {
  RegionCode key, *hit;
  key.id = id;
  hit = cache_n ? bsearch(&key, cache_codes, cache_n, sizeof(RegionCode), region_code_cmp) : NULL;
  return hit ? hit->postcode : NULL;
}

/* The identity of the map's current row, or NULL when there is no map of
 * that name. Runs inside SPI. */
static char *map_key(const char *map_name, int32 *srid) {
  Oid argtypes[1] = {TEXTOID};
  Datum values[1];
  values[0] = CStringGetTextDatum(map_name);
  bool isnull;
  if (SPI_execute_with_args("SELECT m.xmin::pg_catalog.text OPERATOR(pg_catalog.||) '/' OPERATOR(pg_catalog.||) "
                            "m.ctid::pg_catalog.text, m.srid FROM ppc.map m WHERE m.name OPERATOR(pg_catalog.=) $1",
                            1, argtypes, values, NULL, true, 1) != SPI_OK_SELECT)
    elog(ERROR, "ppc: reading ppc.map failed");
  if (SPI_processed == 0) return NULL;
  *srid = DatumGetInt32(SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 2, &isnull));
  return psprintf("%s/%s/%d", map_name, SPI_getvalue(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1), *srid);
}

/* Reads the map's regions into the core context and their ids and
 * postcodes into mcxt. Runs inside SPI. */
typedef struct RegionsRead {
  RegionCode *codes;
  uint64 n;
} RegionsRead;

static void read_regions(PpcHandle *h, MemoryContext mcxt, const char *map_name, int32 srid, RegionsRead *out) {
  Oid argtypes[1] = {TEXTOID};
  Datum values[1];
  SPIPlanPtr plan;
  Portal portal;
  MemoryContext batch, old;
  uint64 capacity = 0, k;

  batch = AllocSetContextCreate(CurrentMemoryContext, "ppc locator batch", ALLOCSET_DEFAULT_SIZES);
  values[0] = CStringGetTextDatum(map_name);
  plan = SPI_prepare(psprintf("SELECT g.region_id, g.postcode, %s.st_asewkb(g.geom) FROM ppc.map_region g "
                              "WHERE g.map OPERATOR(pg_catalog.=) $1",
                              ppc_postgis_schema()),
                     1, argtypes);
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
      bool id_null, pc_null, g_null;
      Datum did = SPI_getbinval(tup, td, 1, &id_null);
      Datum pc = SPI_getbinval(tup, td, 2, &pc_null);
      Datum g = SPI_getbinval(tup, td, 3, &g_null);
      int32 id;
      bytea *wkb;
      const uint8_t *p;
      size_t len;
      char ref[48];
      if (id_null || g_null) continue;
      id = DatumGetInt32(did);
      if (id <= 0)
        ereport(ERROR, (errcode(ERRCODE_DATA_CORRUPTED),
                        errmsg("ppc: map \"%s\": a row of ppc.map_region has region_id %d, not > 0", map_name, id),
                        errhint("The map's rows were changed by hand; rebuild it with ppc_build_map().")));
      wkb = DatumGetByteaPP(g);
      p = (const uint8_t *)VARDATA_ANY(wkb);
      len = VARSIZE_ANY_EXHDR(wkb);
      /* EWKB with an SRID: byte order, type (flag 0x20000000), SRID */
      if (len >= 9) {
        uint32 type, s;
        bool le = p[0] == 1;
        type = le ? (uint32)p[1] | (uint32)p[2] << 8 | (uint32)p[3] << 16 | (uint32)p[4] << 24
                  : (uint32)p[4] | (uint32)p[3] << 8 | (uint32)p[2] << 16 | (uint32)p[1] << 24;
        s = !(type & 0x20000000) ? 0
            : le ? (uint32)p[5] | (uint32)p[6] << 8 | (uint32)p[7] << 16 | (uint32)p[8] << 24
                 : (uint32)p[8] | (uint32)p[7] << 8 | (uint32)p[6] << 16 | (uint32)p[5] << 24;
        if ((int32)s != srid)
          ereport(ERROR, (errcode(ERRCODE_DATA_CORRUPTED),
                          errmsg("ppc: map \"%s\": region %d is in SRID %d, the map in SRID %d", map_name, id,
                                 (int32)s, srid),
                          errhint("The map's rows were changed by hand; rebuild it with ppc_build_map().")));
      }
      snprintf(ref, sizeof ref, "%d of map \"%.16s\"", id, map_name);
      PPC_CALL(h, ppc_locator_add_region(h->ctx, id, p, len, ref), "ppc.map_region");
      if (out->n == capacity) {
        uint64 want = capacity ? capacity * 2 : 1024;
        Size bytes;
        if (want > MaxAllocHugeSize / sizeof(RegionCode))
          ereport(ERROR, (errcode(ERRCODE_PROGRAM_LIMIT_EXCEEDED),
                          errmsg("ppc: map \"%s\" has too many regions for the locator", map_name)));
        bytes = (Size)want * sizeof(RegionCode);
        out->codes = out->codes ? repalloc_huge(out->codes, bytes) : MemoryContextAllocHuge(mcxt, bytes);
        capacity = want;
      }
      out->codes[out->n].id = id;
      out->codes[out->n].postcode = NULL;
      if (!pc_null) {
        text *t = DatumGetTextPP(pc);
        size_t plen = VARSIZE_ANY_EXHDR(t);
        if (plen > PPC_MAX_POSTCODES)
          ereport(ERROR, (errcode(ERRCODE_DATA_CORRUPTED),
                          errmsg("ppc: map \"%s\": the postcode of region %d is %zu bytes long, at most %d are "
                                 "allowed", map_name, id, plen, PPC_MAX_POSTCODES),
                          errhint("The map's rows were changed by hand; rebuild it with ppc_build_map().")));
        out->codes[out->n].postcode = MemoryContextAlloc(mcxt, plen + 1);
        memcpy(out->codes[out->n].postcode, VARDATA_ANY(t), plen);
        out->codes[out->n].postcode[plen] = '\0';
      }
      ++out->n;
    }
    MemoryContextSwitchTo(old);
    MemoryContextReset(batch);
    SPI_freetuptable(SPI_tuptable);
    CHECK_FOR_INTERRUPTS();
  }
  SPI_cursor_close(portal);
  MemoryContextDelete(batch);
  if (out->n > 1) qsort(out->codes, out->n, sizeof(RegionCode), region_code_cmp);
  for (k = 1; k < out->n; ++k)
    if (out->codes[k].id == out->codes[k - 1].id)
      ereport(ERROR, (errcode(ERRCODE_DATA_CORRUPTED),
                      errmsg("ppc: map \"%s\": region_id %d occurs more than once", map_name, out->codes[k].id),
                      errhint("The map's rows were changed by hand; rebuild it with ppc_build_map().")));
}

/* Builds the locator of a map into the cache. Runs inside SPI. */
static void cache_build(const char *map_name, const char *key, int32 srid) {
  PpcHandle *h;
  MemoryContext mcxt;
  RegionsRead r = {NULL, 0};

  cache_drop();
  /* The core context stays in the handle (freed by its memory context
   * callback if anything below fails) until it is complete. */
  h = ppc_handle_new(0.001);
  mcxt = AllocSetContextCreate(TopMemoryContext, "ppc locator cache", ALLOCSET_DEFAULT_SIZES);
  PG_TRY();
  {
    read_regions(h, mcxt, map_name, srid, &r);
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
  cache_codes = r.codes;
  cache_n = r.n;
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
  int32 srid = 0;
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
  key = map_key(map_name, &srid);
  if (key == NULL)
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_OBJECT), errmsg("ppc: there is no map \"%s\"", map_name),
                    errhint("Build one with ppc_build_map(edges, parcels, map_name => ...); stored maps are in ppc.map.")));
  if (cache_ctx == NULL || cache_key == NULL || strcmp(cache_key, key) != 0) cache_build(map_name, key, srid);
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
        const char *pc = postcode_of(r);
        values[2] = Int32GetDatum(r), nulls[2] = false;
        if (pc) values[1] = CStringGetTextDatum(pc), nulls[1] = false;
      }
    }
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  return (Datum)0;
}

/* Trigger on ppc.map_region (BEFORE INSERT OR UPDATE OR DELETE FOR EACH
 * ROW, and AFTER TRUNCATE): a row written other than by ppc itself changes
 * its map's row in ppc.map (rows_changed + 1), so that every cached locator
 * of that map (keyed on the map row's version) is rebuilt. */
Datum ppc_region_rows_changed(PG_FUNCTION_ARGS) {
  TriggerData *td = (TriggerData *)fcinfo->context;
  HeapTuple result;
  if (!CALLED_AS_TRIGGER(fcinfo)) elog(ERROR, "ppc: ppc_region_rows_changed is a trigger function");
  result = TRIGGER_FIRED_BY_UPDATE(td->tg_event) ? td->tg_newtuple : td->tg_trigtuple;
  if (ppc_storing) return PointerGetDatum(result);
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  if (TRIGGER_FIRED_BY_TRUNCATE(td->tg_event)) {
    if (SPI_execute("UPDATE ppc.map SET rows_changed = rows_changed OPERATOR(pg_catalog.+) 1", false, 0) !=
        SPI_OK_UPDATE)
      elog(ERROR, "ppc: updating ppc.map failed");
  } else {
    TupleDesc desc = td->tg_relation->rd_att;
    int att = SPI_fnumber(desc, "map");
    HeapTuple tuples[2];
    int i, n = 0;
    if (att <= 0) elog(ERROR, "ppc: ppc.map_region has no column map");
    tuples[n++] = td->tg_trigtuple;
    if (TRIGGER_FIRED_BY_UPDATE(td->tg_event)) {
      /* the new row's map too, when the update moved the row to another */
      bool on, nn;
      Datum o = SPI_getbinval(td->tg_trigtuple, desc, att, &on), m = SPI_getbinval(td->tg_newtuple, desc, att, &nn);
      if (on != nn || (!on && !datumIsEqual(o, m, false, -1))) tuples[n++] = td->tg_newtuple;
    }
    for (i = 0; i < n; ++i) {
      bool isnull;
      Datum name = SPI_getbinval(tuples[i], desc, att, &isnull);
      Oid types[1] = {TEXTOID};
      if (isnull) continue;
      if (SPI_execute_with_args("UPDATE ppc.map SET rows_changed = rows_changed OPERATOR(pg_catalog.+) 1 "
                                "WHERE name OPERATOR(pg_catalog.=) $1",
                                1, types, &name, NULL, false, 0) != SPI_OK_UPDATE)
        elog(ERROR, "ppc: updating ppc.map failed");
    }
  }
  SPI_finish();
  return PointerGetDatum(TRIGGER_FIRED_BY_TRUNCATE(td->tg_event) ? NULL : result);
}
