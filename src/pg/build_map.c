/*
 * ppc PostgreSQL layer: ppc_build_map(), M1 to M4 in one call, and storing
 * its rows.
 *
 * ppc_build_map() reads the caller's tables with the caller's privileges,
 * runs M1-M4 and keeps the result as this backend's pending build. Then,
 * as the extension's owner (owner.c), it replaces the map in four
 * statements that stream the rows without copying them through a
 * tuplestore: INSERT ... SELECT FROM (SELECT _ppc_pending_faces()) (a
 * value-per-call function in a target list is not materialized), and
 * likewise the edges, regions and anomalies. The row functions are not
 * executable by PUBLIC; each checks on every call that the pending build
 * is still the one it started with (a generation number), so that nothing
 * can make them read a build that was replaced under them.
 *
 * A pending build left behind by an error is freed at the end of the
 * (sub)transaction, and by the next build.
 */
#include "ppc_pg.h"

#include <math.h>

#include "access/heapam.h"
#include "access/htup_details.h"
#include "access/tableam.h"
#include "executor/tuptable.h"
#include "pgstat.h"
#include "access/xact.h"
#include "catalog/pg_type.h"
#include "executor/spi.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "portability/instr_time.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/float.h"
#include "utils/json.h"
#include "utils/jsonb.h"
#include "utils/lsyscache.h"
#include "utils/memutils.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_build_map);
PPC_FUNCTION(ppc_build_voronoi_map);
PPC_FUNCTION(ppc_pending_faces);
PPC_FUNCTION(ppc_pending_edges);
PPC_FUNCTION(ppc_pending_regions);
PPC_FUNCTION(ppc_pending_anomalies);
PPC_FUNCTION(ppc_pending_stitch_face);
PPC_FUNCTION(ppc_store_stitched);

/* The build whose rows are being stored (at most one per backend). */
static ppc_ctx *pending = NULL;
/* Which build `pending` is: a row function's first call notes it, and every
 * later call checks it. */
static uint64 pending_generation = 0;
/* A build is being stored: no other build may start inside it (from a
 * trigger or a function its statements call). */
static bool build_active = false;
static SubTransactionId pending_subxact = InvalidSubTransactionId;
static bool pending_callbacks = false;

/* The error path frees in a thread (as ppc_handle_reset does), so that an
 * aborting transaction does not wait for the arrangement's free. */
static void pending_discard(void) {
  ++pending_generation;
  if (pending) {
    ppc_ctx_discard(pending);
    pending = NULL;
  }
}

static void pending_at_xact_end(XactEvent event, void *arg) {
  (void)arg;
  if (ppc_xact_event_ends(event)) pending_discard();
}

/* A subtransaction that aborts takes the build made inside it along (a
 * build made later than the aborting subtransaction began is inside it). */
static void pending_at_subxact_abort(SubXactEvent event, SubTransactionId subxact, SubTransactionId parent,
                                     void *arg) {
  (void)parent;
  (void)arg;
  if (event == SUBXACT_EVENT_ABORT_SUB && pending && pending_subxact >= subxact) pending_discard();
}

static ppc_ctx *pending_or_error(void) {
  if (pending == NULL)
    ereport(ERROR, (errcode(ERRCODE_OBJECT_NOT_IN_PREREQUISITE_STATE),
                    errmsg("ppc: no map build is pending in this transaction"),
                    errhint("This is an internal function of ppc_build_map(); call ppc_build_map().")));
  return pending;
}

/* Fills the values (and nulls, preset to false) of row i. */
typedef void (*row_fill)(const ppc_ctx *ctx, size_t i, Datum *v, bool *nl);

#define ROW_MAX_ATTS 10 /* the most columns of a row function below */

/* A value-per-call row function: the rows of the pending build that count
 * and fill give, in the result type declared in SQL. Row values are made
 * in the caller's per-row memory (reset before the next call). */
static Datum rows_srf(FunctionCallInfo fcinfo, size_t (*count)(const ppc_ctx *), row_fill fill, int natts) {
  FuncCallContext *fc;
  if (SRF_IS_FIRSTCALL()) {
    MemoryContext old;
    TupleDesc td;
    fc = SRF_FIRSTCALL_INIT();
    old = MemoryContextSwitchTo(fc->multi_call_memory_ctx);
    if (get_call_result_type(fcinfo, NULL, &td) != TYPEFUNC_COMPOSITE)
      ereport(ERROR, (errcode(ERRCODE_FEATURE_NOT_SUPPORTED), errmsg("ppc: row function called in a wrong context")));
    if (td->natts != natts)
      ereport(ERROR, (errcode(ERRCODE_OBJECT_NOT_IN_PREREQUISITE_STATE),
                      errmsg("ppc: the SQL definition of this function has %d columns, the library makes %d",
                             td->natts, natts),
                      errhint("The installed library and the extension's SQL differ: reinstall ppc and run "
                              "ALTER EXTENSION ppc UPDATE (or drop and create the extension).")));
    fc->tuple_desc = BlessTupleDesc(td);
    fc->max_calls = count(pending_or_error());
    fc->user_fctx = MemoryContextAlloc(fc->multi_call_memory_ctx, sizeof(uint64));
    *(uint64 *)fc->user_fctx = pending_generation;
    MemoryContextSwitchTo(old);
  }
  fc = SRF_PERCALL_SETUP();
  if (*(uint64 *)fc->user_fctx != pending_generation || pending == NULL)
    ereport(ERROR, (errcode(ERRCODE_OBJECT_NOT_IN_PREREQUISITE_STATE),
                    errmsg("ppc: the pending map build was replaced or freed while its rows were being read"),
                    errhint("This is an internal function of ppc_build_map(); call ppc_build_map().")));
  if (fc->call_cntr < fc->max_calls) {
    Datum v[ROW_MAX_ATTS];
    bool nl[ROW_MAX_ATTS] = {false};
    if ((fc->call_cntr & 4095) == 0) CHECK_FOR_INTERRUPTS();
    fill(pending, fc->call_cntr, v, nl);
    SRF_RETURN_NEXT(fc, HeapTupleGetDatum(heap_form_tuple(fc->tuple_desc, v, nl)));
  }
  SRF_RETURN_DONE(fc);
}

/* (id, parcel_id, source_face_id, origin, postcodes, iteration, q, area, region, wkb) */
static void fill_face(const ppc_ctx *ctx, size_t i, Datum *v, bool *nl) {
  ppc_face_row r;
  ppc_face_get(ctx, i, &r);
  v[0] = Int32GetDatum(r.face_id);
  if (r.parcel_id) v[1] = CStringGetTextDatum(r.parcel_id); else nl[1] = true;
  v[2] = Int32GetDatum(r.source_face_id);
  v[3] = CStringGetTextDatum(r.origin);
  if (r.n_postcodes > 0) v[4] = ppc_text_array(r.postcodes, r.n_postcodes); else nl[4] = true;
  if (r.iteration >= 0) v[5] = Int32GetDatum(r.iteration); else nl[5] = true;
  v[6] = Float8GetDatum(r.q);
  v[7] = Float8GetDatum(r.area);
  if (r.region_id > 0) v[8] = Int32GetDatum(r.region_id); else nl[8] = true;
  v[9] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len));
}

/* (id, left_face, right_face, kind, wkb) */
static void fill_edge(const ppc_ctx *ctx, size_t i, Datum *v, bool *nl) {
  ppc_edge_row r;
  (void)nl;
  ppc_edge_get(ctx, i, &r);
  v[0] = Int32GetDatum((int32)(i + 1));
  v[1] = Int32GetDatum(r.left_face);
  v[2] = Int32GetDatum(r.right_face);
  v[3] = CStringGetTextDatum(r.kind);
  v[4] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len));
}

/* (id, postcodes, n_faces, n_addressed, n_assigned, n_parts, q, area, wkb) */
static void fill_region(const ppc_ctx *ctx, size_t i, Datum *v, bool *nl) {
  ppc_region_row r;
  ppc_region_get(ctx, i, &r);
  v[0] = Int32GetDatum(r.region_id);
  if (r.n_postcodes > 0) v[1] = ppc_text_array(r.postcodes, r.n_postcodes); else nl[1] = true;
  v[2] = Int32GetDatum(r.n_faces);
  v[3] = Int32GetDatum(r.n_addressed);
  v[4] = Int32GetDatum(r.n_assigned);
  v[5] = Int32GetDatum(r.n_parts);
  v[6] = Float8GetDatum(r.q);
  v[7] = Float8GetDatum(r.area);
  v[8] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len));
}

/* (kind, parcel_id, face_id, detail, wkb) */
static void fill_anomaly(const ppc_ctx *ctx, size_t i, Datum *v, bool *nl) {
  ppc_anomaly_row r;
  ppc_anomaly_get(ctx, i, &r);
  v[0] = CStringGetTextDatum(r.kind);
  if (r.parcel_id) v[1] = CStringGetTextDatum(r.parcel_id); else nl[1] = true;
  if (r.face_id > 0) v[2] = Int32GetDatum(r.face_id); else nl[2] = true;
  if (r.detail && r.detail[0]) v[3] = CStringGetTextDatum(r.detail); else nl[3] = true;
  if (r.wkb) v[4] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len)); else nl[4] = true;
}

Datum ppc_pending_faces(PG_FUNCTION_ARGS) { return rows_srf(fcinfo, ppc_face_count, fill_face, 10); }
Datum ppc_pending_edges(PG_FUNCTION_ARGS) { return rows_srf(fcinfo, ppc_edge_count, fill_edge, 5); }
Datum ppc_pending_regions(PG_FUNCTION_ARGS) { return rows_srf(fcinfo, ppc_region_count, fill_region, 9); }
Datum ppc_pending_anomalies(PG_FUNCTION_ARGS) { return rows_srf(fcinfo, ppc_anomaly_count, fill_anomaly, 5); }

/* _ppc_pending_stitch_face(id): (postcodes, iteration, q, region) of face
 * `id` (1..n) of the stitched build being stored. */
Datum ppc_pending_stitch_face(PG_FUNCTION_ARGS) {
  const ppc_ctx *ctx = pending_or_error();
  int32 id = PG_GETARG_INT32(0);
  size_t n = ppc_stitch_face_count(ctx);
  TupleDesc td;
  Datum v[4];
  bool nl[4] = {false, false, false, false};
  ppc_stitch_face r;
  if (id < 1 || (size_t)id > n)
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: the stitched build has no face %d (it has %zu)", id, n),
                    errhint("This is an internal function of ppc_partition_map(); call ppc_partition_map().")));
  if (get_call_result_type(fcinfo, NULL, &td) != TYPEFUNC_COMPOSITE || td->natts != 4)
    elog(ERROR, "ppc: _ppc_pending_stitch_face has an unexpected result type");
  td = BlessTupleDesc(td);
  ppc_stitch_face_get(ctx, (size_t)id - 1, &r);
  if (r.face_id != id) elog(ERROR, "ppc: stitched face %d is stored as face %d", id, r.face_id);
  if (r.n_postcodes > 0) v[0] = ppc_text_array(r.postcodes, r.n_postcodes); else nl[0] = true;
  if (r.iteration >= 0) v[1] = Int32GetDatum(r.iteration); else nl[1] = true;
  v[2] = Float8GetDatum(r.q);
  if (r.region_id > 0) v[3] = Int32GetDatum(r.region_id); else nl[3] = true;
  PG_RETURN_DATUM(HeapTupleGetDatum(heap_form_tuple(td, v, nl)));
}


/* A statistic of the finished build (0 when it has none of that name). */
static double stat_of(const ppc_ctx *ctx, const char *want) {
  size_t i, n = ppc_stat_count(ctx);
  for (i = 0; i < n; ++i) {
    const char *name;
    double v;
    ppc_stat_get(ctx, i, &name, &v);
    if (strcmp(name, want) == 0) return v;
  }
  return 0;
}

/* A build whose map would be of no use is an error, not a new map: the old
 * map of that name stays (nothing has been written yet). */
static void require_useful(PpcHandle *h) {
  size_t i, n = ppc_region_count(h->ctx), coded = 0;
  double faces = stat_of(h->ctx, "faces"), parcels = stat_of(h->ctx, "parcels"),
         located = stat_of(h->ctx, "parcels_located");
  for (i = 0; i < n; ++i) {
    ppc_region_row r;
    ppc_region_get(h->ctx, i, &r);
    if (r.n_postcodes > 0) ++coded;
  }
  if (coded > 0) return;
  ppc_handle_free(h);
  if (faces == 0)
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: the edges enclose no face, so the map would have no region"),
                    errdetail("%.0f parcels were read; no edge ring is closed.", parcels),
                    errhint("The edges must be the parcel boundaries as polylines that meet at their end points; "
                            "an existing map of that name is left as it was.")));
  ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                  errmsg("ppc: no face of the map got a postcode, so the map would have no postcode region"),
                  errdetail("%.0f faces; %.0f of %.0f parcel location points lie in a face; %zu regions, none with a "
                            "postcode.", faces, located, parcels, n),
                  errhint("Check that the parcels' location points lie inside the edges' faces (same SRID and "
                          "area) and that postcode_column names the postcodes; an existing map of that name is left "
                          "as it was.")));
}


/* A JSON number (PostgreSQL's shortest float8 text), or a string for the
 * values JSON has no number for. */
static void json_float(StringInfo b, double v) {
  if (isnan(v) || isinf(v))
    escape_json(b, float8out_internal(v));
  else
    appendStringInfoString(b, float8out_internal(v));
}

/* The map row's parameters as JSON text: arguments 3 .. 22 of the call
 * (and connect_parts, buildings, building_tolerance and infrastructure,
 * arguments 23 to 26 of ppc_build_map);
 * the extent as the summary read with it (srid, type, points, area, md5 of
 * its EWKB). */
static char *parameters_json(FunctionCallInfo fcinfo, const char *extent_summary) {
  static const char *const names[] = {"edge_geom_column", "parcel_id_column", "location_column", "culture_column",
                                      "postcode_column", "snap", "arc_tolerance", "infrastructure_codes",
                                      "steiner_spacing", "false2_max_area", "junctions", "branches",
                                      "branches_at_postcode_boundaries_only", "skeletonize", "two_phase",
                                      "split_multi", "extent", "gap_area", "stray_points", "unreachable"};
  StringInfoData b;
  int k;
  initStringInfo(&b);
  appendStringInfoChar(&b, '{');
  for (k = 0; k < (int)lengthof(names); ++k) {
    int arg = 3 + k;
    Oid t = get_fn_expr_argtype(fcinfo->flinfo, arg);
    if (k > 0) appendStringInfoString(&b, ", ");
    escape_json(&b, names[k]);
    appendStringInfoString(&b, ": ");
    if (PG_ARGISNULL(arg))
      appendStringInfoString(&b, "null");
    else if (strcmp(names[k], "extent") == 0)
      appendStringInfoString(&b, extent_summary ? extent_summary : "null");
    else if (t == NAMEOID)
      escape_json(&b, NameStr(*PG_GETARG_NAME(arg)));
    else if (t == FLOAT8OID)
      json_float(&b, PG_GETARG_FLOAT8(arg));
    else if (t == BOOLOID)
      appendStringInfoString(&b, PG_GETARG_BOOL(arg) ? "true" : "false");
    else if (t == TEXTOID)
      escape_json(&b, text_to_cstring(PG_GETARG_TEXT_PP(arg)));
    else if (t == TEXTARRAYOID) {
      Datum *elems;
      bool *enulls;
      int n, i;
      deconstruct_array(PG_GETARG_ARRAYTYPE_P(arg), TEXTOID, -1, false, TYPALIGN_INT, &elems, &enulls, &n);
      appendStringInfoChar(&b, '[');
      for (i = 0; i < n; ++i) {
        if (i > 0) appendStringInfoString(&b, ", ");
        if (enulls[i])
          appendStringInfoString(&b, "null");
        else
          escape_json(&b, TextDatumGetCString(elems[i]));
      }
      appendStringInfoChar(&b, ']');
    } else
      elog(ERROR, "ppc: argument %d of ppc_build_map has an unexpected type %u", arg + 1, t);
  }
  if (PG_NARGS() == 27) {
    appendStringInfo(&b, ", \"connect_parts\": %s, \"buildings\": ", PG_GETARG_BOOL(23) ? "true" : "false");
    if (PG_ARGISNULL(24))
      appendStringInfoString(&b, "null");
    else {
      Oid rel = PG_GETARG_OID(24);
      char *relname = get_rel_name(rel);
      escape_json(&b, relname ? quote_qualified_identifier(get_namespace_name(get_rel_namespace(rel)), relname) : "?");
    }
    appendStringInfoString(&b, ", \"building_tolerance\": ");
    json_float(&b, PG_GETARG_FLOAT8(25));
    appendStringInfoString(&b, ", \"infrastructure\": ");
    escape_json(&b, text_to_cstring(PG_GETARG_TEXT_PP(26)));
  }
  appendStringInfoChar(&b, '}');
  return b.data;
}

/* The core's statistics and the build's seconds as JSON text. */
static char *stats_json(const ppc_ctx *ctx, double seconds_build) {
  StringInfoData b;
  size_t i, n = ppc_stat_count(ctx);
  initStringInfo(&b);
  appendStringInfoChar(&b, '{');
  for (i = 0; i < n; ++i) {
    const char *name;
    double v;
    ppc_stat_get(ctx, i, &name, &v);
    escape_json(&b, name);
    appendStringInfoString(&b, ": ");
    json_float(&b, v);
    appendStringInfoString(&b, ", ");
  }
  appendStringInfoString(&b, "\"seconds_build\": ");
  json_float(&b, seconds_build);
  appendStringInfoChar(&b, '}');
  return b.data;
}

/* ---- writing the rows straight into the map's new tables ---- */

#define STORE_BATCH 1000

/* The SRID of an EWKB (0: none). */
static int32 ewkb_srid(const uint8_t *p, size_t len) {
  uint32 type, s;
  bool le;
  if (len < 9) return 0;
  le = p[0] == 1;
  type = le ? (uint32)p[1] | (uint32)p[2] << 8 | (uint32)p[3] << 16 | (uint32)p[4] << 24
            : (uint32)p[4] | (uint32)p[3] << 8 | (uint32)p[2] << 16 | (uint32)p[1] << 24;
  if (!(type & 0x20000000)) return 0;
  s = le ? (uint32)p[5] | (uint32)p[6] << 8 | (uint32)p[7] << 16 | (uint32)p[8] << 24
         : (uint32)p[8] | (uint32)p[7] << 8 | (uint32)p[6] << 16 | (uint32)p[5] << 24;
  return (int32)s;
}

static Datum store_geom(PpcGeomOut *g, const uint8_t *wkb, size_t len, int32 srid, const char *what, size_t i) {
  if (ewkb_srid(wkb, len) != srid)
    elog(ERROR, "ppc: %s row %zu is in SRID %d, the map in SRID %d", what, i, ewkb_srid(wkb, len), srid);
  return ppc_geom_from_wkb(g, wkb, len);
}

static bool one_of(const char *s, const char *const *set) {
  for (; *set; ++set)
    if (strcmp(s, *set) == 0) return true;
  return false;
}

/* The pending build's rows of one kind into the bare table rel, in
 * batches of STORE_BATCH with table_multi_insert (as COPY does): no
 * executor, no per-row WAL record. The table has no index, trigger or
 * rule yet; what its constraints say (NOT NULL, the origin and kind
 * values, the geometry's SRID) is checked here. */
static uint64 store_direct(Relation rel, int kind, int32 srid) {
  static const int natts[4] = {10, 5, 10, 5};
  static const char *const origins[] = {"addressed", "unaddressed", "infrastructure", "no_parcel", NULL};
  static const char *const kinds[] = {"boundary", "skeleton", "split", NULL};
  const ppc_ctx *ctx = pending_or_error();
  size_t n = kind == PPC_FACES ? ppc_face_count(ctx)
             : kind == PPC_EDGES ? ppc_edge_count(ctx)
             : kind == PPC_REGIONS ? ppc_region_count(ctx) : ppc_anomaly_count(ctx);
  size_t i;
  int used = 0, k;
  TupleTableSlot *slots[STORE_BATCH];
  MemoryContext batch, slotcxt, old;
  BulkInsertState bis;
  CommandId cid = GetCurrentCommandId(true);
  PpcGeomOut g;
  uint64 generation = pending_generation;
  if (RelationGetDescr(rel)->natts != natts[kind])
    elog(ERROR, "ppc: the new table %s has %d columns, not %d", RelationGetRelationName(rel),
         RelationGetDescr(rel)->natts, natts[kind]);
  ppc_geom_out_init(&g);
  /* One 8 MB block, kept across resets (a batch of faces or edges needs
   * 1-3 MB): the storing mallocs no block per batch. After a large build
   * glibc's heap is full of the core's freed chunks and every malloc of a
   * block searches it (21 % of storing the 1M map's rows). */
  batch = AllocSetContextCreate(CurrentMemoryContext, "ppc store batch", 0, 8 * 1024 * 1024, 8 * 1024 * 1024);
  bis = GetBulkInsertState();
  /* the slots, and the tuples they form, in a context of their own: a
   * tuple is freed when its slot is cleared and its memory used again */
  slotcxt = AllocSetContextCreate(CurrentMemoryContext, "ppc store slots", 0, 8 * 1024 * 1024, 8 * 1024 * 1024);
  old = MemoryContextSwitchTo(slotcxt);
  for (k = 0; k < STORE_BATCH; ++k) slots[k] = table_slot_create(rel, NULL);
  MemoryContextSwitchTo(old);
  old = MemoryContextSwitchTo(batch);
  for (i = 0; i < n; ++i) {
    TupleTableSlot *s = slots[used];
    Datum *v = s->tts_values;
    bool *nl = s->tts_isnull;
    ExecClearTuple(s);
    memset(nl, 0, sizeof(bool) * natts[kind]);
    if (generation != pending_generation || pending == NULL)
      elog(ERROR, "ppc: the pending map build was replaced or freed while its rows were being stored");
    if (kind == PPC_FACES) {
      ppc_face_row r;
      ppc_face_get(ctx, i, &r);
      if (!one_of(r.origin, origins)) elog(ERROR, "ppc: face %d has origin \"%s\"", r.face_id, r.origin);
      v[0] = Int32GetDatum(r.face_id);
      if (r.parcel_id) v[1] = CStringGetTextDatum(r.parcel_id); else nl[1] = true;
      v[2] = Int32GetDatum(r.source_face_id);
      v[3] = CStringGetTextDatum(r.origin);
      if (r.n_postcodes > 0) v[4] = ppc_text_array(r.postcodes, r.n_postcodes); else nl[4] = true;
      if (r.iteration >= 0) v[5] = Int32GetDatum(r.iteration); else nl[5] = true;
      v[6] = Float8GetDatum(r.q);
      v[7] = Float8GetDatum(r.area);
      if (r.region_id > 0) v[8] = Int32GetDatum(r.region_id); else nl[8] = true;
      v[9] = store_geom(&g, r.wkb, r.wkb_len, srid, "face", i);
    } else if (kind == PPC_EDGES) {
      ppc_edge_row r;
      ppc_edge_get(ctx, i, &r);
      if (!one_of(r.kind, kinds)) elog(ERROR, "ppc: edge %zu has kind \"%s\"", i + 1, r.kind);
      v[0] = Int32GetDatum((int32)(i + 1));
      v[1] = Int32GetDatum(r.left_face);
      v[2] = Int32GetDatum(r.right_face);
      v[3] = CStringGetTextDatum(r.kind);
      v[4] = store_geom(&g, r.wkb, r.wkb_len, srid, "edge", i);
    } else if (kind == PPC_REGIONS) {
      ppc_region_row r;
      ppc_region_get(ctx, i, &r);
      v[0] = Int32GetDatum(r.region_id);
      if (r.n_postcodes > 0) {
        StringInfoData b;
        int j;
        initStringInfo(&b);
        for (j = 0; j < r.n_postcodes; ++j) {
          if (j > 0) appendStringInfoChar(&b, ',');
          appendStringInfoString(&b, r.postcodes[j]);
        }
        v[1] = CStringGetTextDatum(b.data);
        v[2] = ppc_text_array(r.postcodes, r.n_postcodes);
      } else
        nl[1] = nl[2] = true;
      v[3] = Int32GetDatum(r.n_faces);
      v[4] = Int32GetDatum(r.n_addressed);
      v[5] = Int32GetDatum(r.n_assigned);
      v[6] = Int32GetDatum(r.n_parts);
      v[7] = Float8GetDatum(r.q);
      v[8] = Float8GetDatum(r.area);
      v[9] = store_geom(&g, r.wkb, r.wkb_len, srid, "region", i);
    } else {
      ppc_anomaly_row r;
      ppc_anomaly_get(ctx, i, &r);
      v[0] = CStringGetTextDatum(r.kind);
      if (r.parcel_id) v[1] = CStringGetTextDatum(r.parcel_id); else nl[1] = true;
      if (r.face_id > 0) v[2] = Int32GetDatum(r.face_id); else nl[2] = true;
      if (r.detail && r.detail[0]) v[3] = CStringGetTextDatum(r.detail); else nl[3] = true;
      if (r.wkb) v[4] = ppc_geom_from_wkb(&g, r.wkb, r.wkb_len); else nl[4] = true;
    }
    ExecStoreVirtualTuple(s);
    if (++used == STORE_BATCH || i + 1 == n) {
      /* (in the batch context: what heap_multi_insert allocates goes with it) */
      table_multi_insert(rel, slots, used, cid, 0, bis);
      for (k = 0; k < used; ++k) ExecClearTuple(slots[k]);
      used = 0;
      MemoryContextSwitchTo(old);
      MemoryContextReset(batch);
      CHECK_FOR_INTERRUPTS();
      MemoryContextSwitchTo(batch);
    }
  }
  MemoryContextSwitchTo(old);
  FreeBulkInsertState(bis);
  table_finish_bulk_insert(rel, 0);
  for (k = 0; k < STORE_BATCH; ++k) ExecDropSingleTupleTableSlot(slots[k]);
  MemoryContextDelete(slotcxt);
  MemoryContextDelete(batch);
  return (uint64)n;
}

/* Stores the pending build as map `name` in schema nsp, replacing old (if
 * given). Runs in SPI. */
static void store_pending(FunctionCallInfo fcinfo, bool voronoi, Oid nsp, const char *name, const PpcMap *old,
                          double seconds_build, const PpcInputArgs *a, uint64 counts[4], PpcMap *out) {
  const char *pgis = ppc_postgis_schema();
  const char *ext = quote_identifier(get_namespace_name(get_func_namespace(fcinfo->flinfo->fn_oid)));
  PpcMapMeta meta;
  PpcRowSource src[4];
  int k;
  meta.srid = ppc_ctx_srid(pending);
  meta.stats = DirectFunctionCall1(jsonb_in, CStringGetDatum(stats_json(pending, seconds_build)));
  if (voronoi) {
    /* what the SQL of ppc_voronoi_map says about the map: its edges are
     * made from the cells, its parameters are those of that call, and its
     * counts of the user's table win over the build's of the sites */
    meta.edges_table = CStringGetTextDatum("");
    meta.parcels_table = PG_GETARG_DATUM(25);
    meta.parameters = PG_GETARG_DATUM(23);
    meta.stats = DirectFunctionCall2(jsonb_concat, meta.stats, PG_GETARG_DATUM(24));
  } else {
    meta.edges_table = CStringGetTextDatum(DatumGetCString(DirectFunctionCall1(regclassout, PG_GETARG_DATUM(0))));
    meta.parcels_table = CStringGetTextDatum(DatumGetCString(DirectFunctionCall1(regclassout, PG_GETARG_DATUM(1))));
    meta.parameters = DirectFunctionCall1(jsonb_in, CStringGetDatum(parameters_json(fcinfo, a->extent_summary)));
  }
  meta.q = ppc_map_q(pending);
  meta.extent = a->extent;
  meta.extent_type = a->has_extent ? a->extent_type : ppc_geometry_type();
  meta.has_extent = a->has_extent;
  meta.snap = a->snap; /* the extent as the map tiles it: on the grid the build snapped it to */
  src[PPC_FACES].sql = psprintf("SELECT (f).id, (f).parcel_id, (f).source_face_id, (f).origin, (f).postcodes, "
                                "(f).iteration, (f).q, (f).area, (f).region, %s.st_geomfromewkb((f).wkb) "
                                "FROM (SELECT %s._ppc_pending_faces() AS f) x",
                                pgis, ext);
  src[PPC_EDGES].sql = psprintf("SELECT (e).id, (e).left_face, (e).right_face, (e).kind, %s.st_geomfromewkb((e).wkb) "
                                "FROM (SELECT %s._ppc_pending_edges() AS e) x",
                                pgis, ext);
  src[PPC_REGIONS].sql = psprintf("SELECT (g).id, pg_catalog.array_to_string((g).postcodes, ','), (g).postcodes, "
                                  "(g).n_faces, (g).n_addressed, (g).n_assigned, (g).n_parts, (g).q, (g).area, "
                                  "%s.st_geomfromewkb((g).wkb) FROM (SELECT %s._ppc_pending_regions() AS g) x",
                                  pgis, ext);
  src[PPC_ANOMALIES].sql = psprintf("SELECT (a).kind, (a).parcel_id, (a).face_id, (a).detail, "
                                    "%s.st_geomfromewkb((a).wkb) FROM (SELECT %s._ppc_pending_anomalies() AS a) x",
                                    pgis, ext);
  for (k = 0; k < 4; ++k) {
    src[k].nargs = 0;
    src[k].argtype = InvalidOid;
    src[k].arg = (Datum)0;
    src[k].isnull = false;
    src[k].direct = store_direct;
  }
  ppc_map_store(nsp, name, old, &meta, src, counts, out);
}

/* From here the transaction owns h's finished build, not the call: it is
 * the pending build whose rows are stored. */
static void adopt_pending(PpcHandle *h) {
  pending = h->ctx;
  ++pending_generation;
  pending_subxact = GetCurrentSubTransactionId();
  h->ctx = NULL;
}

/* Connects SPI, drops a few retired tables, claims map `name` in nsp for
 * this build (waiting for another session's build or drop of it; another
 * role's map is an error) and readies the pending build's slot. True when
 * the map exists (old: it). */
static bool claim_for_build(Oid nsp, const char *name, const char *given, PpcMap *old) {
  bool exists;
  if (SPI_connect() != SPI_OK_CONNECT) elog(ERROR, "ppc: SPI_connect failed");
  (void)ppc_vacuum_retired(PPC_VACUUM_PER_CALL);
  exists = ppc_map_claim(nsp, name, given, old);
  if (!pending_callbacks) {
    RegisterXactCallback(pending_at_xact_end, NULL);
    RegisterSubXactCallback(pending_at_subxact_abort, NULL);
    pending_callbacks = true;
  }
  pending_discard(); /* one left by a failed build in a subtransaction */
  return exists;
}

/* The stored regions of the map into the call's result. Runs in SPI. */
static void return_regions(ReturnSetInfo *rsinfo, const PpcMap *m) {
  uint64 i;
  ppc_exec_own(psprintf("SELECT g.region_id, g.postcode::pg_catalog.text, g.postcodes, g.n_faces, g.n_addressed, "
                    "g.n_assigned, g.n_parts, g.q, g.area, g.geom FROM ONLY %s g ORDER BY g.region_id",
                    ppc_map_qualified(get_rel_namespace(m->table[PPC_REGIONS]), get_rel_name(m->table[PPC_REGIONS]))),
           0, NULL, NULL, NULL, SPI_OK_SELECT);
  if (SPI_tuptable->tupdesc->natts != rsinfo->setDesc->natts)
    elog(ERROR, "ppc: the map's regions table and ppc_build_map's result differ in their columns");
  for (i = 0; i < SPI_processed; ++i) {
    Datum values[10];
    bool nulls[10];
    heap_deform_tuple(SPI_tuptable->vals[i], SPI_tuptable->tupdesc, values, nulls);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
}

/* ppc_build_map, and (voronoi) the same build of ppc_voronoi_map's cells:
 * _ppc_build_voronoi_map takes ppc_build_map's arguments and then the
 * map's parameters (jsonb), its counts (jsonb) and the parcels table's
 * name (text). */
static Datum build_map(FunctionCallInfo fcinfo, bool voronoi) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcInputArgs a;
  ppc_pipeline p;
  char *map_name;
  PpcHandle *h;
  instr_time t0, t_now;
  double seconds_build, seconds_store, seconds_free;
  uint64 counts[4] = {0, 0, 0, 0};
  char *name;
  Oid nsp;
  int path_level;
  PpcMap old, stored;
  bool exists;
  int infrastructure_mode = 0;

  InitMaterializedSRF(fcinfo, 0);
  INSTR_TIME_SET_CURRENT(t0);
  if (build_active)
    ereport(ERROR, (errcode(ERRCODE_OBJECT_NOT_IN_PREREQUISITE_STATE),
                    errmsg("ppc: ppc_build_map cannot run inside another ppc_build_map of this session")));
  /* every argument is checked before any work */
  if (PG_ARGISNULL(2))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: map_name must be a non-empty text"),
                    errhint("Name the map, e.g. map_name => 'amsterdam-2015'.")));
  map_name = text_to_cstring(PG_GETARG_TEXT_PP(2));
  /* the name through the caller's search_path; then ppc's own */
  nsp = ppc_map_create_target(map_name, &name);
  path_level = ppc_fixed_search_path_begin(
      psprintf("pg_catalog, %s, %s, pg_temp",
               quote_identifier(get_namespace_name(get_func_namespace(fcinfo->flinfo->fn_oid))),
               ppc_postgis_schema()));
  ppc_pipeline_init(&p, PPC_UNTIL_MAP);
  ppc_read_input_args(fcinfo, &a, 3);
  ppc_read_build_options(fcinfo, 11, &p);
  ppc_read_territory_args(fcinfo, &a, 19);
  ppc_read_unreachable(fcinfo, 22, &p);
  if (!voronoi) {
    if (PG_NARGS() != 27 || PG_ARGISNULL(23))
      ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: connect_parts must not be NULL"),
                      errhint("connect_parts => true joins region parts through faces without address; false (the default) keeps M3's map.")));
    p.connect_parts = PG_GETARG_BOOL(23);
    ppc_read_building_args(fcinfo, &a, 24);
    p.buildings = a.has_buildings;
    if (p.buildings && p.two_phase)
      ereport(ERROR, (errcode(ERRCODE_FEATURE_NOT_SUPPORTED), errmsg("ppc: buildings cannot be combined with two_phase"),
                      errhint("Phase 1 of the two-phase merge assigns faces before M2 has made the faces the "
                              "footprints hold together; leave out one of the two.")));
    {
      const char *mode = PG_ARGISNULL(26) ? NULL : text_to_cstring(PG_GETARG_TEXT_PP(26));
      if (mode && strcmp(mode, "codes") == 0)
        infrastructure_mode = 0;
      else if (mode && strcmp(mode, "shape") == 0)
        infrastructure_mode = 1;
      else if (mode && strcmp(mode, "both") == 0)
        infrastructure_mode = 2;
      else
        ereport(ERROR, (errcode(mode ? ERRCODE_INVALID_PARAMETER_VALUE : ERRCODE_NULL_VALUE_NOT_ALLOWED),
                        errmsg("ppc: infrastructure must be 'codes', 'shape' or 'both', got %s",
                               mode ? quote_literal_cstr(strlen(mode) > 40 ? psprintf("%.40s...", mode) : mode)
                                    : "NULL"),
                        errhint("'codes' (the default): road, rail and water faces by culture code; 'shape': by "
                                "shape, long and narrow faces without address in a network (for cadastres without "
                                "codes); 'both': either.")));
      p.infrastructure_by_shape = infrastructure_mode != 0;
    }
  }
  if (voronoi) {
    if (PG_NARGS() != 26 || PG_ARGISNULL(23) || PG_ARGISNULL(24) || PG_ARGISNULL(25))
      ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                      errmsg("ppc: the map's parameters, counts and parcels table must not be NULL"),
                      errhint("This is an internal function of ppc_voronoi_map(); call ppc_voronoi_map().")));
    if (!JB_ROOT_IS_OBJECT(PG_GETARG_JSONB_P(23)) || !JB_ROOT_IS_OBJECT(PG_GETARG_JSONB_P(24)))
      ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                      errmsg("ppc: the map's parameters and counts must be JSON objects"),
                      errhint("This is an internal function of ppc_voronoi_map(); call ppc_voronoi_map().")));
    p.voronoi = 1;
  }

  /* The name first: a second build of it waits here, not after its own
   * build; another role's name is refused before any work. */
  exists = claim_for_build(nsp, name, map_name, &old);

  h = ppc_handle_new(a.snap);
  PPC_CALL(h, ppc_set_infrastructure_mode(h->ctx, infrastructure_mode), NULL);
  {
    instr_time t_read;
    INSTR_TIME_SET_CURRENT(t_read);
    ppc_read_input(h, &a);
    INSTR_TIME_SET_CURRENT(t_now);
    INSTR_TIME_SUBTRACT(t_now, t_read);
    PPC_CALL(h, ppc_ctx_add_stat(h->ctx, "seconds_read", INSTR_TIME_GET_DOUBLE(t_now)), NULL);
  }
  ppc_run_pipeline(h, &p);
  require_useful(h);

  adopt_pending(h);
  INSTR_TIME_SET_CURRENT(t_now);
  INSTR_TIME_SUBTRACT(t_now, t0);
  seconds_build = INSTR_TIME_GET_DOUBLE(t_now);

  build_active = true;
  PG_TRY();
  {
    ppc_storing = true;
    store_pending(fcinfo, voronoi, nsp, name, exists ? &old : NULL, seconds_build, &a, counts, &stored);
  }
  PG_FINALLY();
  {
    ppc_storing = false;
    build_active = false;
  }
  PG_END_TRY();
  INSTR_TIME_SET_CURRENT(t_now);
  INSTR_TIME_SUBTRACT(t_now, t0);
  seconds_store = INSTR_TIME_GET_DOUBLE(t_now) - seconds_build;
  if (pending) {
    ppc_ctx_free(pending);
    pending = NULL;
  }
  ++pending_generation;
  INSTR_TIME_SET_CURRENT(t_now);
  INSTR_TIME_SUBTRACT(t_now, t0);
  seconds_free = INSTR_TIME_GET_DOUBLE(t_now) - seconds_build - seconds_store;
  ereport(NOTICE, (errmsg("ppc: map \"%s\" stored: " UINT64_FORMAT " face%s, " UINT64_FORMAT " edge%s, " UINT64_FORMAT
                          " region%s, " UINT64_FORMAT " anomal%s%s",
                          map_name, counts[0], counts[0] == 1 ? "" : "s", counts[1], counts[1] == 1 ? "" : "s",
                          counts[2], counts[2] == 1 ? "" : "s", counts[3], counts[3] == 1 ? "y" : "ies",
                          ppc_report_timings
                              ? psprintf(" (%.2f s: rows %.2f, indexes %.2f, ANALYZE %.2f; the build freed in %.2f s)",
                                         seconds_store, stored.store_seconds[0], stored.store_seconds[1],
                                         stored.store_seconds[2], seconds_free)
                              : "")));
  return_regions(rsinfo, &stored);
  SPI_finish();
  ppc_fixed_search_path_end(path_level);
  return (Datum)0;
}

Datum ppc_build_map(PG_FUNCTION_ARGS) { return build_map(fcinfo, false); }
Datum ppc_build_voronoi_map(PG_FUNCTION_ARGS) { return build_map(fcinfo, true); }

/* ---- the stored map of a partitioned build ---- */

static void bad_store_stitched(const char *what) {
  ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: %s", what),
                  errhint("_ppc_store_stitched() is an internal function of the partitioned build "
                          "(docs/partitioned.md); call ppc_partition_map().")));
}

static char *qualified_rel(Oid rel) {
  char *relname = get_rel_name(rel);
  if (relname == NULL) bad_store_stitched(psprintf("relation %u does not exist", rel));
  return quote_qualified_identifier(get_namespace_name(get_rel_namespace(rel)), relname);
}

/* _ppc_store_stitched(map_name, faces, anomalies, srid, snap, origin_x,
 * origin_y, unreachable, edges_table, parcels_table, parameters, stats,
 * extent): the stitch of a partitioned build's faces (the table `faces`,
 * as _ppc_stitch_map reads it, with parcel_id, origin, area and geom),
 * its M3 and M4 and its edge rows, stored as map_name with the
 * partitions' anomalies (the table `anomalies`: kind, parcel_id, face_id,
 * detail, geom) and the stitch's own; returns the stored regions, as
 * ppc_build_map does. */
Datum ppc_store_stitched(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  ppc_pipeline p;
  char *map_name, *name;
  const char *pgis, *ext;
  PpcHandle *h;
  instr_time t0, t_now;
  double snap, seconds_build, seconds_store;
  uint64 counts[4] = {0, 0, 0, 0};
  Oid nsp, faces_rel, anomalies_rel;
  int path_level, k;
  PpcMap old, stored;
  PpcMapMeta meta;
  PpcRowSource src[4];
  bool exists;
  size_t n_faces;

  InitMaterializedSRF(fcinfo, 0);
  INSTR_TIME_SET_CURRENT(t0);
  if (PG_NARGS() != 13) bad_store_stitched("it takes 13 arguments");
  for (k = 0; k < 12; ++k)
    if (PG_ARGISNULL(k)) bad_store_stitched("its arguments must not be NULL (but the extent)");
  if (build_active)
    ereport(ERROR, (errcode(ERRCODE_OBJECT_NOT_IN_PREREQUISITE_STATE),
                    errmsg("ppc: a map cannot be stored inside another ppc_build_map of this session")));
  snap = PG_GETARG_FLOAT8(4);
  if (!(snap > 0) || !isfinite(snap)) bad_store_stitched("snap must be a positive number of metres");
  if (!isfinite(PG_GETARG_FLOAT8(5)) || !isfinite(PG_GETARG_FLOAT8(6))) bad_store_stitched("the origin must be finite");
  if (!JB_ROOT_IS_OBJECT(PG_GETARG_JSONB_P(10)) || !JB_ROOT_IS_OBJECT(PG_GETARG_JSONB_P(11)))
    bad_store_stitched("the map's parameters and stats must be JSON objects");
  faces_rel = PG_GETARG_OID(1);
  anomalies_rel = PG_GETARG_OID(2);
  map_name = text_to_cstring(PG_GETARG_TEXT_PP(0));
  nsp = ppc_map_create_target(map_name, &name);
  path_level = ppc_fixed_search_path_begin(
      psprintf("pg_catalog, %s, %s, pg_temp",
               quote_identifier(get_namespace_name(get_func_namespace(fcinfo->flinfo->fn_oid))),
               ppc_postgis_schema()));
  pgis = ppc_postgis_schema();
  ext = quote_identifier(get_namespace_name(get_func_namespace(fcinfo->flinfo->fn_oid)));
  ppc_pipeline_init(&p, PPC_UNTIL_MAP);
  ppc_read_unreachable(fcinfo, 7, &p);

  exists = claim_for_build(nsp, name, map_name, &old);

  h = ppc_handle_new(snap);
  PPC_CALL(h, ppc_stitch_begin(h->ctx, PG_GETARG_INT32(3), PG_GETARG_FLOAT8(5), PG_GETARG_FLOAT8(6)), NULL);
  ppc_stitch_read_faces(h, faces_rel);
  PPC_CALL(h, ppc_run_stitch(h->ctx, !p.unreachable_null), "the stitch");
  PPC_CALL(h, ppc_stitch_prepare_edges(h->ctx), "the stitch");
  ppc_debug_stats(h);
  n_faces = ppc_stitch_face_count(h->ctx);

  adopt_pending(h);
  INSTR_TIME_SET_CURRENT(t_now);
  INSTR_TIME_SUBTRACT(t_now, t0);
  seconds_build = INSTR_TIME_GET_DOUBLE(t_now);

  meta.srid = PG_GETARG_INT32(3);
  meta.stats = DirectFunctionCall2(jsonb_concat,
                                   DirectFunctionCall1(jsonb_in, CStringGetDatum(stats_json(pending, seconds_build))),
                                   PG_GETARG_DATUM(11));
  meta.edges_table = PG_GETARG_DATUM(8);
  meta.parcels_table = PG_GETARG_DATUM(9);
  meta.parameters = PG_GETARG_DATUM(10);
  meta.q = ppc_map_q(pending);
  meta.has_extent = !PG_ARGISNULL(12);
  meta.extent = meta.has_extent ? PG_GETARG_DATUM(12) : (Datum)0;
  meta.extent_type = meta.has_extent ? get_fn_expr_argtype(fcinfo->flinfo, 12) : ppc_geometry_type();
  meta.snap = snap;
  /* the faces: the partitions' rows with the stitch's postcodes, rounds, Q
   * and regions, looked up by id (no join for the planner to get wrong;
   * their number is checked below) */
  src[PPC_FACES].sql = psprintf("SELECT x.face_id, x.parcel_id, x.source_face_id, x.origin, (x.f).postcodes, "
                                "(x.f).iteration, (x.f).q, x.area, (x.f).region, x.geom "
                                "FROM (SELECT s.*, %s._ppc_pending_stitch_face(s.face_id) AS f FROM %s s OFFSET 0) x",
                                ext, qualified_rel(faces_rel));
  src[PPC_FACES].direct = NULL;
  src[PPC_EDGES].sql = NULL;
  src[PPC_EDGES].direct = store_direct;
  src[PPC_REGIONS].sql = NULL;
  src[PPC_REGIONS].direct = store_direct;
  src[PPC_ANOMALIES].sql = psprintf("SELECT (x.a).kind, (x.a).parcel_id, (x.a).face_id, (x.a).detail, "
                                    "%s.st_geomfromewkb((x.a).wkb) FROM (SELECT %s._ppc_pending_anomalies() AS a) x "
                                    "UNION ALL SELECT a.kind, a.parcel_id, a.face_id, a.detail, a.geom FROM %s a",
                                    pgis, ext, qualified_rel(anomalies_rel));
  src[PPC_ANOMALIES].direct = NULL;
  for (k = 0; k < 4; ++k) {
    src[k].nargs = 0;
    src[k].argtype = InvalidOid;
    src[k].arg = (Datum)0;
    src[k].isnull = false;
  }
  build_active = true;
  PG_TRY();
  {
    ppc_storing = true;
    ppc_map_store(nsp, name, exists ? &old : NULL, &meta, src, counts, &stored);
  }
  PG_FINALLY();
  {
    ppc_storing = false;
    build_active = false;
  }
  PG_END_TRY();
  if (counts[PPC_FACES] != (uint64)n_faces)
    elog(ERROR, "ppc: the stitch has %zu faces, but " UINT64_FORMAT " were stored", n_faces, counts[PPC_FACES]);
  INSTR_TIME_SET_CURRENT(t_now);
  INSTR_TIME_SUBTRACT(t_now, t0);
  seconds_store = INSTR_TIME_GET_DOUBLE(t_now) - seconds_build;
  pending_discard();
  ereport(NOTICE, (errmsg("ppc: map \"%s\" stored: " UINT64_FORMAT " face%s, " UINT64_FORMAT " edge%s, " UINT64_FORMAT
                          " region%s, " UINT64_FORMAT " anomal%s (stitch %.2f s, storing %.2f s)",
                          map_name, counts[0], counts[0] == 1 ? "" : "s", counts[1], counts[1] == 1 ? "" : "s",
                          counts[2], counts[2] == 1 ? "" : "s", counts[3], counts[3] == 1 ? "y" : "ies",
                          seconds_build, seconds_store)));
  return_regions(rsinfo, &stored);
  SPI_finish();
  ppc_fixed_search_path_end(path_level);
  return (Datum)0;
}
