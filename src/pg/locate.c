/*
 * ppc PostgreSQL layer: batch reverse geocoding. _ppc_locate_xy(map, xs,
 * ys) answers many points in one call with the core's region locator
 * (src/core/locate.h) instead of one GiST search per point.
 *
 * The locator of the last map used stays in the backend: it is rebuilt only
 * when the map's catalog row names another build or regions table, or its
 * rows_changed differs (a statement that writes the regions table other
 * than ppc itself counts there: the trigger ppc_region_rows_changed below),
 * as seen by the calling statement's snapshot.
 *
 * ppc_postcode, ppc_locate and ppc_geocode resolve the map once per call
 * and run one prepared plan per table (and kind of lookup), kept for the
 * session and prepared again when the table changes (a relcache
 * invalidation). Their queries name everything with its schema: they run
 * with the caller's search_path, which resolves the map's name.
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
#include "catalog/namespace.h"
#include "commands/extension.h"
#include "executor/spi.h"
#include "nodes/makefuncs.h"
#include "parser/parse_func.h"
#include "utils/hsearch.h"
#include "utils/inval.h"
#include "utils/lsyscache.h"
#include "utils/syscache.h"
#include "access/genam.h"
#include "access/gist.h"
#include "access/relscan.h"
#include "access/stratnum.h"
#include "access/table.h"
#include "access/tableam.h"
#include "catalog/pg_am.h"
#include "catalog/pg_index.h"
#include "executor/tuptable.h"
#include "utils/acl.h"
#include "utils/rel.h"
#include "utils/rls.h"
#include "utils/snapmgr.h"
#include "storage/lmgr.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/memutils.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_locate_xy);
PPC_FUNCTION(ppc_region_rows_changed);
PPC_FUNCTION(ppc_postcode);
PPC_FUNCTION(ppc_locate);
PPC_FUNCTION(ppc_geocode);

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

/* The identity of the map's current state: build, regions table, rows
 * changed by hand, SRID. */
static char *map_key(const PpcMap *m) {
  return psprintf(INT64_FORMAT "/%u/" INT64_FORMAT "/%d", m->id, m->table[PPC_REGIONS], m->rows_changed, m->srid);
}

static char *table_name(Oid relid) {
  char *rel = get_rel_name(relid);
  Oid nsp = get_rel_namespace(relid);
  if (rel == NULL || !OidIsValid(nsp))
    ereport(ERROR, (errcode(ERRCODE_UNDEFINED_TABLE), errmsg("ppc: a table of the map was dropped (OID %u)", relid),
                    errhint("Drop the map with ppc_drop_map() and build it again.")));
  return ppc_map_qualified(nsp, rel);
}

/* Reads the map's regions into the core context and their ids and
 * postcodes into mcxt. Runs inside SPI. */
typedef struct RegionsRead {
  RegionCode *codes;
  uint64 n;
} RegionsRead;

static void read_regions(PpcHandle *h, MemoryContext mcxt, const char *map_name, const PpcMap *m, RegionsRead *out) {
  SPIPlanPtr plan;
  int32 srid = m->srid;
  Portal portal;
  MemoryContext batch, old;
  uint64 capacity = 0, k;

  batch = AllocSetContextCreate(CurrentMemoryContext, "ppc locator batch", ALLOCSET_DEFAULT_SIZES);
  plan = SPI_prepare(psprintf("SELECT g.region_id::pg_catalog.int4, g.postcode::pg_catalog.text, "
                              "%s.st_asewkb(g.geom) FROM ONLY %s g",
                              ppc_postgis_schema(), table_name(m->table[PPC_REGIONS])),
                     0, NULL);
  if (plan == NULL) elog(ERROR, "ppc: SPI_prepare failed: %s", SPI_result_code_string(SPI_result));
  portal = SPI_cursor_open(NULL, plan, NULL, NULL, true);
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
                        errmsg("ppc: map \"%s\": a row of its regions table has region_id %d, not > 0", map_name, id),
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
static void cache_build(const char *map_name, const char *key, const PpcMap *m) {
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
    read_regions(h, mcxt, map_name, m, &r);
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
  PpcMap m;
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
  ppc_map_find_or_error(map_name, &m);
  key = map_key(&m);
  if (cache_ctx == NULL || cache_key == NULL || strcmp(cache_key, key) != 0) cache_build(map_name, key, &m);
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

/* Trigger of every map's regions table (AFTER INSERT OR UPDATE OR DELETE
 * OR TRUNCATE FOR EACH STATEMENT): a statement that writes it other than
 * ppc itself counts in the map's row in ppc.map (rows_changed + 1), so that
 * every cached locator of that map (keyed on it) is rebuilt. Written as the
 * extension's owner: the table's owner cannot write ppc.map. */
Datum ppc_region_rows_changed(PG_FUNCTION_ARGS) {
  TriggerData *td = (TriggerData *)fcinfo->context;
  PpcAsOwner s = {0};
  if (!CALLED_AS_TRIGGER(fcinfo)) elog(ERROR, "ppc: ppc_region_rows_changed is a trigger function");
  if (!TRIGGER_FIRED_FOR_STATEMENT(td->tg_event) || !TRIGGER_FIRED_AFTER(td->tg_event))
    elog(ERROR, "ppc: ppc_region_rows_changed must be an AFTER ... FOR EACH STATEMENT trigger");
  if (ppc_storing) return PointerGetDatum(NULL);
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  PG_TRY();
  {
    Oid types[1] = {OIDOID};
    Datum v[1];
    v[0] = ObjectIdGetDatum(RelationGetRelid(td->tg_relation));
    ppc_as_owner_begin(&s);
    if (SPI_execute_with_args("UPDATE ppc.map SET rows_changed = rows_changed OPERATOR(pg_catalog.+) 1 "
                              "WHERE region_table::pg_catalog.oid OPERATOR(pg_catalog.=) $1",
                              1, types, v, NULL, false, 0) != SPI_OK_UPDATE)
      elog(ERROR, "ppc: updating ppc.map failed");
  }
  PG_FINALLY();
  { ppc_as_owner_end(&s); }
  PG_END_TRY();
  SPI_finish();
  return PointerGetDatum(NULL);
}

/* ---- single lookups ---- */

enum { LOOKUP_POSTCODE = 0, LOOKUP_LOCATE = 1, LOOKUP_GEOCODE = 2 };

typedef struct PlanKey {
  Oid relid; /* the faces table for LOOKUP_LOCATE, else the regions table */
  Oid other; /* the regions table for LOOKUP_LOCATE */
  int kind;
} PlanKey;
typedef struct PlanEntry {
  PlanKey key;
  SPIPlanPtr plan;
  bool stale;
  /* LOOKUP_POSTCODE: the regions table's GiST index and columns, for the
   * direct index scan (checked once per table version) */
  bool direct_checked, direct_ok;
  Oid index, overlap_proc;
  AttrNumber a_id, a_pc, a_geom;
} PlanEntry;
static HTAB *plans = NULL;
static bool plans_stale = false; /* some entry was invalidated: sweep those whose table is gone */
static bool callbacks_registered = false;
/* PostGIS's st_srid and geometrytype, for the point's checks */
static bool fn_valid = false;
static FmgrInfo fn_srid, fn_type, fn_intersects;

static void plans_inval(Datum arg, Oid relid) {
  HASH_SEQ_STATUS st;
  PlanEntry *e;
  (void)arg;
  if (plans == NULL) return;
  hash_seq_init(&st, plans);
  while ((e = hash_seq_search(&st)) != NULL)
    if (!OidIsValid(relid) || e->key.relid == relid || e->key.other == relid) {
      e->stale = true;
      plans_stale = true;
    }
}

/* Frees the plans of tables that were dropped (a rebuilt map's retired
 * tables): the cache stays as large as the maps in use. Never from the
 * invalidation callback itself, which may run while a plan executes. */
static void plans_sweep(void) {
  HASH_SEQ_STATUS st;
  PlanEntry *e;
  if (!plans_stale || plans == NULL) return;
  plans_stale = false;
  hash_seq_init(&st, plans);
  while ((e = hash_seq_search(&st)) != NULL) {
    if (!e->stale) continue;
    if (SearchSysCacheExists1(RELOID, ObjectIdGetDatum(e->key.relid)) &&
        (!OidIsValid(e->key.other) || SearchSysCacheExists1(RELOID, ObjectIdGetDatum(e->key.other))))
      continue;
    if (e->plan) SPI_freeplan(e->plan);
    (void)hash_search(plans, &e->key, HASH_REMOVE, NULL);
  }
}

static void fn_inval(Datum arg, int cacheid, uint32 hashvalue) {
  (void)arg;
  (void)cacheid;
  (void)hashvalue;
  fn_valid = false;
}

static void lookup_init(void) {
  if (!callbacks_registered) {
    CacheRegisterRelcacheCallback(plans_inval, (Datum)0);
    CacheRegisterSyscacheCallback(PROCOID, fn_inval, (Datum)0);
    callbacks_registered = true;
  }
  if (plans == NULL) {
    HASHCTL ctl;
    memset(&ctl, 0, sizeof ctl);
    ctl.keysize = sizeof(PlanKey);
    ctl.entrysize = sizeof(PlanEntry);
    plans = hash_create("ppc lookup plans", 64, &ctl, HASH_ELEM | HASH_BLOBS);
  }
  if (!fn_valid) {
    Oid geom = ppc_geometry_type();
    char *schema = get_namespace_name(ppc_postgis_namespace());
    Oid f1 = LookupFuncName(list_make2(makeString(schema), makeString("st_srid")), 1, &geom, false);
    Oid f2 = LookupFuncName(list_make2(makeString(schema), makeString("geometrytype")), 1, &geom, false);
    Oid two[2] = {geom, geom};
    Oid f3 = LookupFuncName(list_make2(makeString(schema), makeString("st_intersects")), 2, two, false);
    fmgr_info_cxt(f1, &fn_srid, TopMemoryContext);
    fmgr_info_cxt(f2, &fn_type, TopMemoryContext);
    fmgr_info_cxt(f3, &fn_intersects, TopMemoryContext);
    fn_valid = true;
  }
}

/* The plan of a lookup on the map's tables, prepared once per table. */
static SPIPlanPtr lookup_plan(const PpcMap *m, int kind) {
  PlanKey key;
  PlanEntry *e;
  bool found;
  memset(&key, 0, sizeof key);
  key.kind = kind;
  key.relid = kind == LOOKUP_LOCATE ? m->table[PPC_FACES] : m->table[PPC_REGIONS];
  key.other = kind == LOOKUP_LOCATE ? m->table[PPC_REGIONS] : InvalidOid;
  plans_sweep();
  e = hash_search(plans, &key, HASH_ENTER, &found);
  if (found && !e->stale && e->plan) return e->plan;
  if (found && e->plan) {
    SPI_freeplan(e->plan);
    e->plan = NULL;
  }
  e->direct_checked = false;
  {
    const char *pgis = ppc_postgis_schema();
    char *sql;
    Oid types[1];
    SPIPlanPtr p;
    if (kind == LOOKUP_POSTCODE) {
      /* the fence (OFFSET 0) holds only the spatial test, so that the plan
       * is the GiST search, never a walk in region_id order */
      sql = psprintf("SELECT g.postcode::pg_catalog.text FROM (SELECT c.postcode, c.region_id FROM ONLY %s c "
                     "WHERE %s.st_intersects(c.geom, $1) OFFSET 0) g ORDER BY g.region_id LIMIT 1",
                     table_name(key.relid), pgis);
      types[0] = ppc_geometry_type();
    } else if (kind == LOOKUP_LOCATE) {
      sql = psprintf("SELECT pg_catalog.array_to_string(f.postcodes, ','), f.postcodes::pg_catalog.text[], "
                     "f.parcel_id::pg_catalog.text, f.face_id::pg_catalog.int4, f.origin::pg_catalog.text, "
                     "f.q::pg_catalog.float8, g.q::pg_catalog.float8 "
                     "FROM (SELECT c.postcodes, c.parcel_id, c.face_id, c.origin, c.q, c.region_id FROM ONLY %s c "
                     "WHERE %s.st_intersects(c.geom, $1) OFFSET 0) f "
                     "LEFT JOIN ONLY %s g ON g.region_id OPERATOR(pg_catalog.=) f.region_id "
                     "ORDER BY f.face_id LIMIT 1",
                     table_name(key.relid), pgis, table_name(key.other));
      types[0] = ppc_geometry_type();
    } else {
      sql = psprintf("SELECT g.region_id::pg_catalog.int4, g.postcodes::pg_catalog.text[], g.n_parts::pg_catalog.int4, "
                     "g.q::pg_catalog.float8, %s.st_pointonsurface(g.geom), g.geom::%s.geometry FROM ONLY %s g "
                     "WHERE g.postcodes OPERATOR(pg_catalog.@>) ARRAY[$1]::pg_catalog.text[] ORDER BY g.region_id",
                     pgis, pgis, table_name(key.relid));
      types[0] = TEXTOID;
    }
    p = SPI_prepare_cursor(sql, 1, types, CURSOR_OPT_GENERIC_PLAN);
    if (p == NULL) {
      hash_search(plans, &key, HASH_REMOVE, NULL);
      elog(ERROR, "ppc: preparing the lookup on the map's tables failed: %s", SPI_result_code_string(SPI_result));
    }
    if (SPI_keepplan(p) != 0) elog(ERROR, "ppc: SPI_keepplan failed");
    e->plan = p;
    e->stale = false;
    return p;
  }
}

/* Whether the point is a point in the map's SRID already. */
static bool point_is_ready(Datum point, const PpcMap *m) {
  int32 srid = DatumGetInt32(FunctionCall1(&fn_srid, point));
  text *type = DatumGetTextPP(FunctionCall1(&fn_type, point));
  return srid == m->srid && VARSIZE_ANY_EXHDR(type) == 5 && memcmp(VARDATA_ANY(type), "POINT", 5) == 0;
}

/* The point in the map's SRID (transformed if needed), or an ERROR. Runs
 * in SPI. */
static Datum map_point(Datum point, const PpcMap *m, const char *given) {
  if (point_is_ready(point, m)) return point;
  {
    Oid types[3] = {ppc_geometry_type(), INT4OID, TEXTOID};
    Datum v[3];
    bool isnull;
    v[0] = point;
    v[1] = Int32GetDatum(m->srid);
    v[2] = CStringGetTextDatum(given);
    if (SPI_execute_with_args(psprintf("SELECT %s._ppc_map_point($1, $2, $3)",
                                       quote_identifier(get_namespace_name(ppc_extension_namespace()))),
                              3, types, v, NULL, true, 1) != SPI_OK_SELECT ||
        SPI_processed != 1)
      elog(ERROR, "ppc: checking the point failed");
    return SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1, &isnull);
  }
}

static void require_type(TupleDesc td, int att, Oid want) {
  if (att > td->natts || getBaseType(SPI_gettypeid(td, att)) != want)
    ereport(ERROR, (errcode(ERRCODE_DATA_CORRUPTED), errmsg("ppc: the map's tables have unexpected column types"),
                    errhint("The map's tables were altered by hand; rebuild it with ppc_build_map().")));
}

/* The entry of the regions table's direct lookup, checked: a plain table
 * the caller may read whole without row-level security, with a GiST index
 * on geom alone and columns region_id int4, postcode text, geom geometry.
 * NULL: use the SPI plan (which applies every rule PostgreSQL has). */
static PlanEntry *direct_entry(const PpcMap *m) {
  PlanKey key;
  PlanEntry *e;
  bool found;
  Oid relid = m->table[PPC_REGIONS], user = GetUserId();
  /* Locked first, then checked (as RangeVarGetRelidExtended does): the
   * lock accepts pending invalidations, so a REVOKE, a new policy or a
   * dropped index committed before it are seen by the checks below. */
  LockRelationOid(relid, AccessShareLock);
  memset(&key, 0, sizeof key);
  key.kind = LOOKUP_POSTCODE;
  key.relid = relid;
  plans_sweep();
  e = hash_search(plans, &key, HASH_ENTER, &found);
  if (!found) {
    e->plan = NULL;
    e->stale = false;
    e->direct_checked = false;
  }
  if (e->stale) {
    if (e->plan) SPI_freeplan(e->plan);
    e->plan = NULL;
    e->stale = false;
    e->direct_checked = false;
  }
  /* privileges and row security are the caller's: checked on every call */
  if (pg_class_aclcheck(relid, user, ACL_SELECT) != ACLCHECK_OK ||
      pg_namespace_aclcheck(m->nsp, user, ACL_USAGE) != ACLCHECK_OK ||
      check_enable_rls(relid, InvalidOid, true) != RLS_NONE)
    return NULL;
  if (!e->direct_checked) {
    Relation heap = table_open(relid, AccessShareLock);
    TupleDesc td = RelationGetDescr(heap);
    Oid geom = ppc_geometry_type();
    List *indexes;
    ListCell *lc;
    int k;
    e->direct_ok = false;
    e->a_id = e->a_pc = e->a_geom = InvalidAttrNumber;
    for (k = 0; k < td->natts; ++k) {
      Form_pg_attribute a = TupleDescAttr(td, k);
      if (a->attisdropped) continue;
      if (strcmp(NameStr(a->attname), "region_id") == 0 && a->atttypid == INT4OID) e->a_id = a->attnum;
      if (strcmp(NameStr(a->attname), "postcode") == 0 && a->atttypid == TEXTOID) e->a_pc = a->attnum;
      if (strcmp(NameStr(a->attname), "geom") == 0 && a->atttypid == geom) e->a_geom = a->attnum;
    }
    if (heap->rd_rel->relkind == RELKIND_RELATION && e->a_id && e->a_pc && e->a_geom) {
      indexes = RelationGetIndexList(heap);
      foreach (lc, indexes) {
        Relation ir = index_open(lfirst_oid(lc), AccessShareLock);
        Form_pg_index ix = ir->rd_index;
        if (ir->rd_rel->relam == GIST_AM_OID && ix->indnatts == 1 && ix->indkey.values[0] == e->a_geom &&
            ix->indisvalid && ix->indisready && heap_attisnull(ir->rd_indextuple, Anum_pg_index_indpred, NULL) &&
            heap_attisnull(ir->rd_indextuple, Anum_pg_index_indexprs, NULL)) {
          Oid op = get_opfamily_member(ir->rd_opfamily[0], geom, geom, RTOverlapStrategyNumber);
          if (OidIsValid(op)) {
            e->index = RelationGetRelid(ir);
            e->overlap_proc = get_opcode(op);
            e->direct_ok = OidIsValid(e->overlap_proc);
          }
        }
        index_close(ir, AccessShareLock);
        if (e->direct_ok) break;
      }
      list_free(indexes);
    }
    table_close(heap, NoLock);
    e->direct_checked = true;
  }
  return e->direct_ok ? e : NULL;
}

/* The lowest region_id's postcode among the regions that intersect the
 * point, by a scan of the GiST index (the plan the SPI query would run,
 * without the executor). */
static void direct_postcode(PlanEntry *e, Datum point, MemoryContext caller, Datum *result, bool *isnull) {
  Relation heap = table_open(e->key.relid, AccessShareLock);
  Relation idx = index_open(e->index, AccessShareLock);
  ScanKeyData key;
  IndexScanDesc scan;
  TupleTableSlot *slot = table_slot_create(heap, NULL);
  int32 best = 0;
  bool have = false;
  uint64 n = 0;
  ScanKeyEntryInitialize(&key, 0, 1, RTOverlapStrategyNumber, ppc_geometry_type(), InvalidOid, e->overlap_proc,
                         point);
  scan = index_beginscan(heap, idx, ActiveSnapshotSet() ? GetActiveSnapshot() : GetTransactionSnapshot(), 1, 0);
  index_rescan(scan, &key, 1, NULL, 0);
  *isnull = true;
  while (index_getnext_slot(scan, ForwardScanDirection, slot)) {
    bool n_id, n_geom, n_pc;
    Datum id = slot_getattr(slot, e->a_id, &n_id);
    Datum g = slot_getattr(slot, e->a_geom, &n_geom);
    if ((++n & 1023) == 0) CHECK_FOR_INTERRUPTS();
    if (n_id || n_geom || (have && DatumGetInt32(id) >= best)) continue;
    if (!DatumGetBool(FunctionCall2Coll(&fn_intersects, InvalidOid, g, point))) continue;
    best = DatumGetInt32(id);
    have = true;
    {
      Datum pc = slot_getattr(slot, e->a_pc, &n_pc);
      MemoryContext old = MemoryContextSwitchTo(caller);
      if (!*isnull) pfree(DatumGetPointer(*result));
      *isnull = n_pc;
      if (!n_pc) *result = datumCopy(pc, false, -1);
      MemoryContextSwitchTo(old);
    }
  }
  index_endscan(scan);
  ExecDropSingleTupleTableSlot(slot);
  index_close(idx, NoLock);
  table_close(heap, NoLock);
}

/* ppc_postcode(point, map_name): the postcode(s) at a point. */
Datum ppc_postcode(PG_FUNCTION_ARGS) {
  MemoryContext caller = CurrentMemoryContext;
  char *given;
  PpcMap m;
  Datum result = (Datum)0;
  bool isnull = true;
  if (PG_ARGISNULL(1))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: map_name must not be NULL")));
  given = text_to_cstring(PG_GETARG_TEXT_PP(1));
  ppc_map_find_or_error(given, &m);
  if (!PG_ARGISNULL(0)) {
    Datum point = PG_GETARG_DATUM(0);
    PlanEntry *e;
    lookup_init();
    if (point_is_ready(point, &m) && (e = direct_entry(&m)) != NULL) {
      direct_postcode(e, point, caller, &result, &isnull);
      if (isnull) PG_RETURN_NULL();
      PG_RETURN_DATUM(result);
    }
  }
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  if (!PG_ARGISNULL(0)) {
    Datum point;
    int rc;
    point = map_point(PG_GETARG_DATUM(0), &m, given);
    rc = SPI_execute_plan(lookup_plan(&m, LOOKUP_POSTCODE), &point, NULL, true, 1);
    if (rc != SPI_OK_SELECT) elog(ERROR, "ppc: the lookup failed: %s", SPI_result_code_string(rc));
    if (SPI_processed == 1) {
      Datum d;
      require_type(SPI_tuptable->tupdesc, 1, TEXTOID);
      d = SPI_getbinval(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, 1, &isnull);
      if (!isnull) {
        MemoryContext spi = MemoryContextSwitchTo(caller);
        result = datumCopy(d, false, -1);
        MemoryContextSwitchTo(spi);
      }
    }
  }
  SPI_finish();
  if (isnull) PG_RETURN_NULL();
  PG_RETURN_DATUM(result);
}

/* ppc_locate(point, map_name): the face at a point (ppc_location). */
Datum ppc_locate(PG_FUNCTION_ARGS) {
  MemoryContext caller = CurrentMemoryContext;
  char *given;
  PpcMap m;
  TupleDesc rd;
  HeapTuple out = NULL;
  if (PG_ARGISNULL(1))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: map_name must not be NULL")));
  if (get_call_result_type(fcinfo, NULL, &rd) != TYPEFUNC_COMPOSITE || rd->natts != 7)
    ereport(ERROR, (errcode(ERRCODE_FEATURE_NOT_SUPPORTED), errmsg("ppc: ppc_locate's result type is not ppc_location")));
  given = text_to_cstring(PG_GETARG_TEXT_PP(1));
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  ppc_map_find_or_error(given, &m);
  if (!PG_ARGISNULL(0)) {
    Datum point;
    int rc;
    lookup_init();
    point = map_point(PG_GETARG_DATUM(0), &m, given);
    rc = SPI_execute_plan(lookup_plan(&m, LOOKUP_LOCATE), &point, NULL, true, 1);
    if (rc != SPI_OK_SELECT) elog(ERROR, "ppc: the lookup failed: %s", SPI_result_code_string(rc));
    if (SPI_processed == 1) {
      static const Oid want[7] = {TEXTOID, TEXTARRAYOID, TEXTOID, INT4OID, TEXTOID, FLOAT8OID, FLOAT8OID};
      Datum v[7];
      bool nl[7];
      int k;
      MemoryContext spi;
      for (k = 0; k < 7; ++k) require_type(SPI_tuptable->tupdesc, k + 1, want[k]);
      heap_deform_tuple(SPI_tuptable->vals[0], SPI_tuptable->tupdesc, v, nl);
      spi = MemoryContextSwitchTo(caller);
      rd = BlessTupleDesc(rd);
      out = heap_form_tuple(rd, v, nl);
      MemoryContextSwitchTo(spi);
    }
  }
  SPI_finish();
  if (out == NULL) PG_RETURN_NULL();
  PG_RETURN_DATUM(HeapTupleGetDatum(out));
}

/* ppc_geocode(postcode, map_name): the regions of a postcode. */
Datum ppc_geocode(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  char *given;
  PpcMap m;
  InitMaterializedSRF(fcinfo, 0);
  if (PG_ARGISNULL(1))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: map_name must not be NULL")));
  given = text_to_cstring(PG_GETARG_TEXT_PP(1));
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  ppc_map_find_or_error(given, &m);
  if (!PG_ARGISNULL(0)) {
    Datum pc = PG_GETARG_DATUM(0);
    int rc;
    uint64 i;
    lookup_init();
    rc = SPI_execute_plan(lookup_plan(&m, LOOKUP_GEOCODE), &pc, NULL, true, 0);
    if (rc != SPI_OK_SELECT) elog(ERROR, "ppc: the lookup failed: %s", SPI_result_code_string(rc));
    if (SPI_tuptable->tupdesc->natts != rsinfo->setDesc->natts)
      elog(ERROR, "ppc: ppc_geocode's result and its query differ in their columns");
    for (i = 0; i < SPI_processed; ++i) {
      Datum v[6];
      bool nl[6];
      heap_deform_tuple(SPI_tuptable->vals[i], SPI_tuptable->tupdesc, v, nl);
      tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, v, nl);
    }
  }
  SPI_finish();
  return (Datum)0;
}
