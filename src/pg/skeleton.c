/*
 * ppc PostgreSQL layer: step M2 as SQL. ppc_skeletonize() runs M1 and M2
 * and returns the skeleton segments, branches, (optionally) triangles and
 * the parts the infrastructure faces were split into.
 */
#include "ppc_pg.h"

#include <math.h>

#include "funcapi.h"
#include "miscadmin.h"
#include "utils/builtins.h"
#include "utils/tuplestore.h"

PPC_FUNCTION(ppc_skeletonize);

void ppc_read_skeleton_options(FunctionCallInfo fcinfo, int first, bool with_triangles, ppc_skeleton_options *o) {
  int i;
  char *junctions, *branches;
  for (i = first; i < first + (with_triangles ? 6 : 5); ++i)
    if (PG_ARGISNULL(i))
      ereport(ERROR, (errcode(ERRCODE_NULL_VALUE_NOT_ALLOWED), errmsg("ppc: skeleton options must not be NULL"),
                      errhint("Leave an option out to get its default.")));
  o->steiner_spacing = PG_GETARG_FLOAT8(first);
  o->false2_max_area = PG_GETARG_FLOAT8(first + 1);
  if (!(o->steiner_spacing >= 0) || isinf(o->steiner_spacing))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: steiner_spacing must be >= 0 metres, got %g", o->steiner_spacing),
                    errhint("0 turns Steiner points off; about the road width (e.g. 15) is the paper's suggestion.")));
  if (o->steiner_spacing > 0 && o->steiner_spacing < 0.1)
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: steiner_spacing %g m is too small", o->steiner_spacing),
                    errhint("Use at least 0.1 m (or 0 for none).")));
  if (!(o->false2_max_area >= 0) || isinf(o->false2_max_area))
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE),
                    errmsg("ppc: false2_max_area must be >= 0 square metres, got %g", o->false2_max_area),
                    errhint("0 turns the false 2-triangle filter off.")));
  junctions = text_to_cstring(PG_GETARG_TEXT_PP(first + 2));
  if (strcmp(junctions, "jones") == 0)
    o->junctions = PPC_JUNCTIONS_JONES;
  else if (strcmp(junctions, "delucia-black") == 0)
    o->junctions = PPC_JUNCTIONS_DELUCIA_BLACK;
  else
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: unknown junctions rule \"%s\"", junctions),
                    errhint("Use 'jones' or 'delucia-black'.")));
  branches = text_to_cstring(PG_GETARG_TEXT_PP(first + 3));
  if (strcmp(branches, "closest") == 0)
    o->branches = PPC_BRANCHES_CLOSEST;
  else if (strcmp(branches, "shortest-edge") == 0)
    o->branches = PPC_BRANCHES_SHORTEST_EDGE;
  else if (strcmp(branches, "none") == 0)
    o->branches = PPC_BRANCHES_NONE;
  else
    ereport(ERROR, (errcode(ERRCODE_INVALID_PARAMETER_VALUE), errmsg("ppc: unknown branches rule \"%s\"", branches),
                    errhint("Use 'closest', 'shortest-edge' or 'none'.")));
  o->branches_at_postcode_boundaries_only = PG_GETARG_BOOL(first + 4);
  o->keep_triangles = with_triangles ? PG_GETARG_BOOL(first + 5) : 0;
  o->force_sweep = 0;
  o->no_rows = 0;
}

Datum ppc_skeletonize(PG_FUNCTION_ARGS) {
  ReturnSetInfo *rsinfo = (ReturnSetInfo *)fcinfo->resultinfo;
  PpcInputArgs a;
  ppc_pipeline p;
  PpcHandle *h;
  PpcGeomOut g;
  size_t i, n;

  InitMaterializedSRF(fcinfo, 0);
  ppc_pipeline_init(&p, PPC_UNTIL_SKELETON);
  ppc_read_input_args(fcinfo, &a, 2);
  ppc_read_skeleton_options(fcinfo, 10, true, &p.skeleton);
  ppc_read_territory_args(fcinfo, &a, 16);
  ppc_geom_out_init(&g);
  h = ppc_run_build(&a, &p);

  n = ppc_skeleton_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_skeleton_row r;
    Datum values[6];
    bool nulls[6] = {false, true, false, true, false, false};
    if ((i & 4095) == 0) CHECK_FOR_INTERRUPTS();
    ppc_skeleton_get(h->ctx, i, &r);
    values[0] = CStringGetTextDatum(r.kind);
    values[2] = Int32GetDatum(r.source_face_id);
    if (r.triangle_type >= 0) values[4] = Int32GetDatum(r.triangle_type); else nulls[4] = true;
    values[5] = ppc_geom_from_wkb(&g, r.wkb, r.wkb_len);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  n = ppc_face_count(h->ctx);
  for (i = 0; i < n; ++i) {
    ppc_face_row r;
    Datum values[6];
    bool nulls[6] = {false, false, false, false, true, false};
    if ((i & 4095) == 0) CHECK_FOR_INTERRUPTS();
    ppc_face_get(h->ctx, i, &r);
    if (!r.is_infrastructure) continue;
    values[0] = CStringGetTextDatum("part");
    values[1] = Int32GetDatum(r.face_id);
    values[2] = Int32GetDatum(r.source_face_id);
    if (r.parcel_id) values[3] = CStringGetTextDatum(r.parcel_id); else nulls[3] = true;
    values[5] = ppc_geom_from_wkb(&g, r.wkb, r.wkb_len);
    tuplestore_putvalues(rsinfo->setResult, rsinfo->setDesc, values, nulls);
  }
  ppc_handle_free(h);
  return (Datum)0;
}
