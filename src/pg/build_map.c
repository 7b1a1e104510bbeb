/*
 * ppc PostgreSQL layer: M1 to M4 in one call, and the rows of the result.
 *
 * ppc_build_map() (SQL) stores a map in four statements without copying
 * its rows through a tuplestore:
 *   1. _ppc_build_map_run() reads the input, runs M1-M4 and keeps the core
 *      context as this backend's pending build; it returns the statistics;
 *   2. INSERT ... SELECT FROM (SELECT _ppc_pending_faces()) streams the
 *      faces one row per call (a value-per-call function in the target
 *      list is not materialized), and likewise the edges, regions and
 *      anomalies;
 *   3. _ppc_pending_release() frees the pending build.
 * A pending build left behind by an error (or by a caller that never
 * releases it) is freed at the end of the transaction, and by the next
 * _ppc_build_map_run() of the backend.
 */
#include "ppc_pg.h"

#include "access/htup_details.h"
#include "access/xact.h"
#include "catalog/pg_type.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "portability/instr_time.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/memutils.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_build_map_run);
PPC_FUNCTION(ppc_pending_srid);
PPC_FUNCTION(ppc_pending_faces);
PPC_FUNCTION(ppc_pending_edges);
PPC_FUNCTION(ppc_pending_regions);
PPC_FUNCTION(ppc_pending_anomalies);
PPC_FUNCTION(ppc_pending_release);

/* The build whose rows are being stored (at most one per backend). */
static ppc_ctx *pending = NULL;
static SubTransactionId pending_subxact = InvalidSubTransactionId;
static bool pending_callbacks = false;

/* The error path frees in a thread (as ppc_handle_reset does), so that an
 * aborting transaction does not wait for the arrangement's free. */
static void pending_discard(void) {
  if (pending) {
    ppc_ctx_discard(pending);
    pending = NULL;
  }
}

static void pending_at_xact_end(XactEvent event, void *arg) {
  (void)arg;
  switch (event) {
    case XACT_EVENT_COMMIT:
    case XACT_EVENT_PARALLEL_COMMIT:
    case XACT_EVENT_ABORT:
    case XACT_EVENT_PARALLEL_ABORT:
    case XACT_EVENT_PREPARE:
      pending_discard();
      break;
    default:
      break;
  }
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

Datum ppc_build_map_run(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcInputArgs a;
  ppc_skeleton_options o;
  bool do_skeleton, two_phase, split_multi;
  PpcHandle *h;
  size_t i, n;
  instr_time t_read, t_now;

  InitMaterializedSRF(fcinfo, 0);
  ppc_read_input_args(fcinfo, &a);
  ppc_read_skeleton_options(fcinfo, 10, &o);
  o.keep_triangles = 0;
  o.no_rows = 1; /* the map has the split faces; the skeleton's own rows would be made for nothing */
  if (PG_ARGISNULL(16))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: skeletonize must not be NULL")));
  do_skeleton = PG_GETARG_BOOL(16);
  if (PG_ARGISNULL(17))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: two_phase must not be NULL")));
  two_phase = PG_GETARG_BOOL(17);
  if (PG_ARGISNULL(18))
    ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: split_multi must not be NULL")));
  split_multi = PG_GETARG_BOOL(18);
  if (two_phase) {
    /* Recommendation 1 of the paper: merge up to the infrastructure first,
     * then branch only where the merged areas have different postcodes. */
    o.branches_at_postcode_boundaries_only = 1;
  }
  if (!pending_callbacks) {
    RegisterXactCallback(pending_at_xact_end, NULL);
    RegisterSubXactCallback(pending_at_subxact_abort, NULL);
    pending_callbacks = true;
  }
  pending_discard(); /* one left by a failed build in a subtransaction */

  h = ppc_handle_new(a.snap);
  INSTR_TIME_SET_CURRENT(t_read);
  ppc_read_input(h, &a);
  INSTR_TIME_SET_CURRENT(t_now);
  INSTR_TIME_SUBTRACT(t_now, t_read);
  PPC_CALL(h, ppc_ctx_add_stat(h->ctx, "seconds_read", INSTR_TIME_GET_DOUBLE(t_now)), NULL);
  PPC_CALL(h, ppc_run_load(h->ctx), NULL);
  if (split_multi) PPC_CALL(h, ppc_run_split_multi(h->ctx), NULL);
  if (two_phase) PPC_CALL(h, ppc_run_assign_phase1(h->ctx), NULL);
  if (do_skeleton) PPC_CALL(h, ppc_run_skeletonize(h->ctx, &o), NULL);
  PPC_CALL(h, ppc_run_assign(h->ctx), NULL);
  PPC_CALL(h, ppc_prepare_faces(h->ctx), NULL);
  PPC_CALL(h, ppc_prepare_edges(h->ctx), NULL);
  PPC_CALL(h, ppc_run_merge(h->ctx), NULL);
  ppc_debug_stats(h);

  n = ppc_stat_count(h->ctx);
  for (i = 0; i < n; ++i) {
    const char *name;
    double v;
    Datum values[2];
    bool nulls[2] = {false, false};
    ppc_stat_get(h->ctx, i, &name, &v);
    values[0] = CStringGetTextDatum(name);
    values[1] = Float8GetDatum(v);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  /* From here the transaction owns the context, not the call. */
  pending = h->ctx;
  pending_subxact = GetCurrentSubTransactionId();
  h->ctx = NULL;
  return (Datum)0;
}

Datum ppc_pending_srid(PG_FUNCTION_ARGS) {
  (void)fcinfo;
  PG_RETURN_INT32(ppc_ctx_srid(pending_or_error()));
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
    MemoryContextSwitchTo(old);
  }
  fc = SRF_PERCALL_SETUP();
  if (fc->call_cntr < fc->max_calls) {
    Datum v[ROW_MAX_ATTS];
    bool nl[ROW_MAX_ATTS] = {false};
    if ((fc->call_cntr & 4095) == 0) CHECK_FOR_INTERRUPTS();
    fill(pending_or_error(), fc->call_cntr, v, nl);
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

/* The normal end: frees the pending build in line. */
Datum ppc_pending_release(PG_FUNCTION_ARGS) {
  (void)fcinfo;
  if (pending) {
    ppc_ctx_free(pending);
    pending = NULL;
  }
  PG_RETURN_VOID();
}
