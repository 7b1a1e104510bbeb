/*
 * ppc PostgreSQL layer: step M1 as SQL. ppc_faces() returns one row per
 * face of the arrangement with its parcel attributes; ppc_load_anomalies()
 * lists what M1 found wrong with the input.
 */
#include "ppc_pg.h"

#include "catalog/pg_type.h"
#include "funcapi.h"
#include "miscadmin.h"
#include "utils/array.h"
#include "utils/builtins.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_faces);
PPC_FUNCTION(ppc_load_anomalies);

/* Runs M1 on the function's inputs: returns a handle with the faces ready. */
static PpcHandle *run_load(FunctionCallInfo fcinfo) {
  PpcInputArgs a;
  ppc_pipeline p;
  ppc_read_input_args(fcinfo, &a, 2);
  ppc_read_territory_args(fcinfo, &a, 10);
  ppc_pipeline_init(&p, PPC_UNTIL_FACES);
  return ppc_run_build(&a, &p);
}

Datum ppc_faces(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcHandle *h;
  PpcGeomOut g;
  size_t i, n;

  InitMaterializedSRF(fcinfo, 0);
  ppc_geom_out_init(&g);
  h = run_load(fcinfo);
  n = ppc_face_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_face_row r;
    Datum values[7];
    bool nulls[7] = {false};
    if ((i & 1023) == 0) CHECK_FOR_INTERRUPTS();
    ppc_face_get(h->ctx, i, &r);
    values[0] = Int32GetDatum(r.face_id);
    if (r.parcel_id) values[1] = CStringGetTextDatum(r.parcel_id); else nulls[1] = true;
    if (r.culture) values[2] = CStringGetTextDatum(r.culture); else nulls[2] = true;
    if (r.n_postcodes > 0) values[3] = ppc_text_array(r.postcodes, r.n_postcodes); else nulls[3] = true;
    values[4] = BoolGetDatum(r.is_infrastructure != 0);
    values[5] = Float8GetDatum(r.area);
    values[6] = ppc_geom_from_wkb(&g, r.wkb, r.wkb_len);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  ppc_handle_free(h);
  return (Datum)0;
}

Datum ppc_load_anomalies(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcHandle *h;
  PpcGeomOut g;
  size_t i, n;

  InitMaterializedSRF(fcinfo, 0);
  ppc_geom_out_init(&g);
  h = run_load(fcinfo);
  n = ppc_anomaly_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_anomaly_row r;
    Datum values[5];
    bool nulls[5] = {false};
    ppc_anomaly_get(h->ctx, i, &r);
    values[0] = CStringGetTextDatum(r.kind);
    if (r.parcel_id) values[1] = CStringGetTextDatum(r.parcel_id); else nulls[1] = true;
    if (r.face_id > 0) values[2] = Int32GetDatum(r.face_id); else nulls[2] = true;
    values[3] = CStringGetTextDatum(r.detail);
    if (r.wkb) values[4] = ppc_geom_from_wkb(&g, r.wkb, r.wkb_len); else nulls[4] = true;
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  ppc_handle_free(h);
  return (Datum)0;
}
