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

/* The first call of a value-per-call row function: n rows of the result
 * type declared in SQL. */
static FuncCallContext *rows_first_call(FunctionCallInfo fcinfo, size_t (*count)(const ppc_ctx *)) {
  FuncCallContext *fc = SRF_FIRSTCALL_INIT();
  MemoryContext old = MemoryContextSwitchTo(fc->multi_call_memory_ctx);
  TupleDesc td;
  if (get_call_result_type(fcinfo, NULL, &td) != TYPEFUNC_COMPOSITE)
    ereport(ERROR, (errcode(ERRCODE_FEATURE_NOT_SUPPORTED), errmsg("ppc: row function called in a wrong context")));
  fc->tuple_desc = BlessTupleDesc(td);
  fc->max_calls = count(pending_or_error());
  MemoryContextSwitchTo(old);
  return fc;
}

/* Row values are made in the caller's per-row memory (reset before the
 * next call). */
static Datum row_datum(FuncCallContext *fc, Datum *values, bool *nulls) {
  if ((fc->call_cntr & 4095) == 0) CHECK_FOR_INTERRUPTS();
  return HeapTupleGetDatum(heap_form_tuple(fc->tuple_desc, values, nulls));
}

Datum ppc_pending_faces(PG_FUNCTION_ARGS) {
  FuncCallContext *fc;
  if (SRF_IS_FIRSTCALL()) rows_first_call(fcinfo, ppc_face_count);
  fc = SRF_PERCALL_SETUP();
  if (fc->call_cntr < fc->max_calls) {
    ppc_face_row r;
    Datum v[10];
    bool nl[10] = {false, true, false, false, true, true, false, false, true, false};
    ppc_face_get(pending_or_error(), fc->call_cntr, &r);
    v[0] = Int32GetDatum(r.face_id);
    if (r.parcel_id) v[1] = CStringGetTextDatum(r.parcel_id), nl[1] = false;
    v[2] = Int32GetDatum(r.source_face_id);
    v[3] = CStringGetTextDatum(r.origin);
    if (r.n_postcodes > 0) v[4] = ppc_text_array(r.postcodes, r.n_postcodes), nl[4] = false;
    if (r.iteration >= 0) v[5] = Int32GetDatum(r.iteration), nl[5] = false;
    v[6] = Float8GetDatum(r.q);
    v[7] = Float8GetDatum(r.area);
    if (r.region_id > 0) v[8] = Int32GetDatum(r.region_id), nl[8] = false;
    v[9] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len));
    SRF_RETURN_NEXT(fc, row_datum(fc, v, nl));
  }
  SRF_RETURN_DONE(fc);
}

Datum ppc_pending_edges(PG_FUNCTION_ARGS) {
  FuncCallContext *fc;
  if (SRF_IS_FIRSTCALL()) rows_first_call(fcinfo, ppc_edge_count);
  fc = SRF_PERCALL_SETUP();
  if (fc->call_cntr < fc->max_calls) {
    ppc_edge_row r;
    Datum v[5];
    bool nl[5] = {false, false, false, false, false};
    ppc_edge_get(pending_or_error(), fc->call_cntr, &r);
    v[0] = Int32GetDatum((int32)(fc->call_cntr + 1));
    v[1] = Int32GetDatum(r.left_face);
    v[2] = Int32GetDatum(r.right_face);
    v[3] = CStringGetTextDatum(r.kind);
    v[4] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len));
    SRF_RETURN_NEXT(fc, row_datum(fc, v, nl));
  }
  SRF_RETURN_DONE(fc);
}

Datum ppc_pending_regions(PG_FUNCTION_ARGS) {
  FuncCallContext *fc;
  if (SRF_IS_FIRSTCALL()) rows_first_call(fcinfo, ppc_region_count);
  fc = SRF_PERCALL_SETUP();
  if (fc->call_cntr < fc->max_calls) {
    ppc_region_row r;
    Datum v[9];
    bool nl[9] = {false, true, false, false, false, false, false, false, false};
    ppc_region_get(pending_or_error(), fc->call_cntr, &r);
    v[0] = Int32GetDatum(r.region_id);
    if (r.n_postcodes > 0) v[1] = ppc_text_array(r.postcodes, r.n_postcodes), nl[1] = false;
    v[2] = Int32GetDatum(r.n_faces);
    v[3] = Int32GetDatum(r.n_addressed);
    v[4] = Int32GetDatum(r.n_assigned);
    v[5] = Int32GetDatum(r.n_parts);
    v[6] = Float8GetDatum(r.q);
    v[7] = Float8GetDatum(r.area);
    v[8] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len));
    SRF_RETURN_NEXT(fc, row_datum(fc, v, nl));
  }
  SRF_RETURN_DONE(fc);
}

Datum ppc_pending_anomalies(PG_FUNCTION_ARGS) {
  FuncCallContext *fc;
  if (SRF_IS_FIRSTCALL()) rows_first_call(fcinfo, ppc_anomaly_count);
  fc = SRF_PERCALL_SETUP();
  if (fc->call_cntr < fc->max_calls) {
    ppc_anomaly_row r;
    Datum v[5];
    bool nl[5] = {false, true, true, true, true};
    ppc_anomaly_get(pending_or_error(), fc->call_cntr, &r);
    v[0] = CStringGetTextDatum(r.kind);
    if (r.parcel_id) v[1] = CStringGetTextDatum(r.parcel_id), nl[1] = false;
    if (r.face_id > 0) v[2] = Int32GetDatum(r.face_id), nl[2] = false;
    if (r.detail && r.detail[0]) v[3] = CStringGetTextDatum(r.detail), nl[3] = false;
    if (r.wkb) v[4] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len)), nl[4] = false;
    SRF_RETURN_NEXT(fc, row_datum(fc, v, nl));
  }
  SRF_RETURN_DONE(fc);
}

/* The normal end: frees the pending build in line. */
Datum ppc_pending_release(PG_FUNCTION_ARGS) {
  (void)fcinfo;
  if (pending) {
    ppc_ctx_free(pending);
    pending = NULL;
  }
  PG_RETURN_VOID();
}
