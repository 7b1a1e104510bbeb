/*
 * ppc PostgreSQL layer: M1 to M4 in one call. _ppc_build_map() returns the
 * face map (faces and edges after the skeleton split, with postcodes and
 * iterations), the regions and the run's statistics as one row set, which
 * ppc_build_map() (SQL) stores in the ppc schema.
 */
#include "ppc_pg.h"

#include <math.h>

#include "catalog/pg_type.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/memutils.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_build_map_raw);

enum { C_KIND, C_ID, C_PARCEL, C_SOURCE, C_ORIGIN, C_POSTCODES, C_ITER, C_LEFT, C_RIGHT, C_NFACES, C_NADDR, C_NASSIGNED,
       C_NPARTS, C_Q, C_AREA, C_WKB, C_REGION, C_NCOLS };

static void put(ReturnSetInfo *rsinfo, Datum *values, bool *nulls) {
  tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
}

Datum ppc_build_map_raw(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcInputArgs a;
  ppc_skeleton_options o;
  bool do_skeleton, two_phase, split_multi;
  PpcHandle *h;
  size_t i, n;
  Datum values[C_NCOLS];
  bool nulls[C_NCOLS];
  Datum k_face, k_edge, k_region, k_stat, k_anomaly;
  MemoryContext row_ctx, old;

  InitMaterializedSRF(fcinfo, 0);
  ppc_read_input_args(fcinfo, &a);
  ppc_read_skeleton_options(fcinfo, 10, &o);
  o.keep_triangles = 0;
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

  h = ppc_handle_new(a.snap);
  ppc_read_input(h, &a);
  PPC_CALL(h, ppc_run_load(h->ctx), NULL);
  if (split_multi) PPC_CALL(h, ppc_run_split_multi(h->ctx), NULL);
  if (two_phase) PPC_CALL(h, ppc_run_assign_phase1(h->ctx), NULL);
  if (do_skeleton) PPC_CALL(h, ppc_run_skeletonize(h->ctx, &o), NULL);
  PPC_CALL(h, ppc_run_assign(h->ctx), NULL);
  PPC_CALL(h, ppc_prepare_faces(h->ctx), NULL);
  PPC_CALL(h, ppc_prepare_edges(h->ctx), NULL);
  PPC_CALL(h, ppc_run_merge(h->ctx), NULL);
  ppc_debug_stats(h);

  /* Each row's values are made in row_ctx, which is reset once the row is in
   * the tuplestore (it copies them): the output of a large map no longer
   * piles up in the query's memory (100 MB at 100,000 parcels). */
  k_face = CStringGetTextDatum("face");
  k_edge = CStringGetTextDatum("edge");
  k_region = CStringGetTextDatum("region");
  k_stat = CStringGetTextDatum("stat");
  k_anomaly = CStringGetTextDatum("anomaly");
  row_ctx = AllocSetContextCreate(CurrentMemoryContext, "ppc output row", ALLOCSET_DEFAULT_SIZES);
  old = MemoryContextSwitchTo(row_ctx);
  n = ppc_face_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_face_row r;
    memset(nulls, true, sizeof nulls);
    if ((i & 4095) == 0) CHECK_FOR_INTERRUPTS();
    ppc_face_get(h->ctx, i, &r);
    values[C_KIND] = k_face, nulls[C_KIND] = false;
    values[C_ID] = Int32GetDatum(r.face_id), nulls[C_ID] = false;
    if (r.parcel_id) values[C_PARCEL] = CStringGetTextDatum(r.parcel_id), nulls[C_PARCEL] = false;
    values[C_SOURCE] = Int32GetDatum(r.source_face_id), nulls[C_SOURCE] = false;
    values[C_ORIGIN] = CStringGetTextDatum(r.origin), nulls[C_ORIGIN] = false;
    if (r.n_postcodes > 0) values[C_POSTCODES] = ppc_text_array(r.postcodes, r.n_postcodes), nulls[C_POSTCODES] = false;
    if (r.iteration >= 0) values[C_ITER] = Int32GetDatum(r.iteration), nulls[C_ITER] = false;
    values[C_Q] = Float8GetDatum(r.q), nulls[C_Q] = false;
    values[C_AREA] = Float8GetDatum(r.area), nulls[C_AREA] = false;
    values[C_WKB] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len)), nulls[C_WKB] = false;
    if (r.region_id > 0) values[C_REGION] = Int32GetDatum(r.region_id), nulls[C_REGION] = false;
    put(rsinfo, values, nulls);
    MemoryContextReset(row_ctx);
  }
  n = ppc_edge_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_edge_row r;
    memset(nulls, true, sizeof nulls);
    if ((i & 4095) == 0) CHECK_FOR_INTERRUPTS();
    ppc_edge_get(h->ctx, i, &r);
    values[C_KIND] = k_edge, nulls[C_KIND] = false;
    values[C_ID] = Int32GetDatum((int32)(i + 1)), nulls[C_ID] = false;
    values[C_ORIGIN] = CStringGetTextDatum(r.kind), nulls[C_ORIGIN] = false;
    values[C_LEFT] = Int32GetDatum(r.left_face), nulls[C_LEFT] = false;
    values[C_RIGHT] = Int32GetDatum(r.right_face), nulls[C_RIGHT] = false;
    values[C_WKB] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len)), nulls[C_WKB] = false;
    put(rsinfo, values, nulls);
    MemoryContextReset(row_ctx);
  }
  n = ppc_region_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_region_row r;
    memset(nulls, true, sizeof nulls);
    ppc_region_get(h->ctx, i, &r);
    values[C_KIND] = k_region, nulls[C_KIND] = false;
    values[C_ID] = Int32GetDatum(r.region_id), nulls[C_ID] = false;
    if (r.n_postcodes > 0) values[C_POSTCODES] = ppc_text_array(r.postcodes, r.n_postcodes), nulls[C_POSTCODES] = false;
    values[C_NFACES] = Int32GetDatum(r.n_faces), nulls[C_NFACES] = false;
    values[C_NADDR] = Int32GetDatum(r.n_addressed), nulls[C_NADDR] = false;
    values[C_NASSIGNED] = Int32GetDatum(r.n_assigned), nulls[C_NASSIGNED] = false;
    values[C_NPARTS] = Int32GetDatum(r.n_parts), nulls[C_NPARTS] = false;
    values[C_Q] = Float8GetDatum(r.q), nulls[C_Q] = false;
    values[C_AREA] = Float8GetDatum(r.area), nulls[C_AREA] = false;
    values[C_WKB] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len)), nulls[C_WKB] = false;
    put(rsinfo, values, nulls);
    MemoryContextReset(row_ctx);
  }
  n = ppc_stat_count(h->ctx);
  for (i = 0; i < n; ++i) {
    const char *name;
    double v;
    memset(nulls, true, sizeof nulls);
    ppc_stat_get(h->ctx, i, &name, &v);
    values[C_KIND] = k_stat, nulls[C_KIND] = false;
    values[C_PARCEL] = CStringGetTextDatum(name), nulls[C_PARCEL] = false;
    values[C_Q] = Float8GetDatum(v), nulls[C_Q] = false;
    put(rsinfo, values, nulls);
    MemoryContextReset(row_ctx);
  }
  n = ppc_anomaly_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_anomaly_row r;
    memset(nulls, true, sizeof nulls);
    ppc_anomaly_get(h->ctx, i, &r);
    values[C_KIND] = k_anomaly, nulls[C_KIND] = false;
    values[C_ORIGIN] = CStringGetTextDatum(r.kind), nulls[C_ORIGIN] = false;
    if (r.parcel_id) values[C_PARCEL] = CStringGetTextDatum(r.parcel_id), nulls[C_PARCEL] = false;
    if (r.face_id > 0) values[C_SOURCE] = Int32GetDatum(r.face_id), nulls[C_SOURCE] = false;
    if (r.wkb) values[C_WKB] = PointerGetDatum(ppc_bytea(r.wkb, r.wkb_len)), nulls[C_WKB] = false;
    put(rsinfo, values, nulls);
    MemoryContextReset(row_ctx);
  }
  MemoryContextSwitchTo(old);
  MemoryContextDelete(row_ctx);
  ppc_handle_free(h);
  return (Datum)0;
}
