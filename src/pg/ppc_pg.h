/*
 * ppc PostgreSQL layer: shared declarations. Plain C; the C++ core is only
 * reached through ppc_core.h, whose functions never throw.
 */
#ifndef PPC_PG_H
#define PPC_PG_H

#include "postgres.h"

#include "fmgr.h"
#include "access/xact.h"
#include "utils/relcache.h"
#include "ppc_core.h"

/* Whether a transaction callback's event ends the transaction (commit,
 * abort or prepare), when what a transaction holds is let go. */
static inline bool ppc_xact_event_ends(XactEvent event) {
  return event == XACT_EVENT_COMMIT || event == XACT_EVENT_PARALLEL_COMMIT || event == XACT_EVENT_ABORT ||
         event == XACT_EVENT_PARALLEL_ABORT || event == XACT_EVENT_PREPARE;
}

/* fmgr entry points: PG_FUNCTION_INFO_V1 does not mark the function itself
 * for export, and the module is built with -fvisibility=hidden. */
#define PPC_FUNCTION(name)  \
  PG_FUNCTION_INFO_V1(name); \
  PGDLLEXPORT Datum name(PG_FUNCTION_ARGS)

/* GUC ppc.report_timings: progress NOTICEs carry seconds. */
extern bool ppc_report_timings;

/* A core context owned by a memory context: freed on normal exit by
 * ppc_handle_free() and on error by the memory context reset callback. */
typedef struct PpcHandle {
  ppc_ctx *ctx;
  MemoryContextCallback cb;
} PpcHandle;

PpcHandle *ppc_handle_new(double snap);
/* The steps' progress lines at DEBUG1 instead of NOTICE (a partition's
 * build: its caller reports per partition). */
void ppc_handle_quiet(PpcHandle *h);
void ppc_handle_free(PpcHandle *h);

/* Reports a failed core call (status != PPC_OK) as an ERROR, after
 * destroying the core context (all C++ objects) first. context names what
 * was being read, e.g. "table lki_edges, column geom" (may be NULL). */
void ppc_fail(PpcHandle *h, int status, const char *context) pg_attribute_noreturn();

/* Calls the core and reports failure. */
#define PPC_CALL(h, expr, context)                 \
  do {                                             \
    int ppc_status_ = (expr);                      \
    if (ppc_status_ != PPC_OK) ppc_fail((h), ppc_status_, (context)); \
  } while (0)

/* The common inputs of the map-building functions, read from fcinfo. */
typedef struct PpcInputArgs {
  Oid edges;
  Oid parcels;
  const char *edge_geom;
  const char *parcel_id;
  const char *location;
  const char *culture; /* NULL: no culture column */
  const char *postcode; /* NULL: no postcode column */
  double snap;
  double arc_tolerance;
  Datum infra_codes; /* text[] or 0 */
  bool has_infra_codes;
  /* the territory (issue 16), read by ppc_read_territory_args */
  Datum extent; /* geometry or 0 */
  Oid extent_type;
  bool has_extent;
  double gap_area;
  bool keep_stray_points;
  char *extent_summary; /* JSON of the extent read (srid, points, area, md5), or NULL; set by ppc_read_input */
  /* building footprints (ppc_build_map's buildings), read by ppc_read_building_args */
  Oid buildings;
  bool has_buildings;
  double building_tolerance;
} PpcInputArgs;

/* Reads the input arguments in the order of the SQL functions (edges,
 * parcels, edge_geom_column, parcel_id_column, location_column,
 * culture_column, postcode_column, snap, arc_tolerance,
 * infrastructure_codes): edges and parcels are arguments 0 and 1, the rest
 * start at argument `rest` (2, or 3 behind ppc_build_map's map_name). */
void ppc_read_input_args(FunctionCallInfo fcinfo, PpcInputArgs *a, int rest);

/* Reads extent (geometry, may be NULL), gap_area and stray_points
 * ('ignore' or 'keep') from arguments first .. first + 2. Without this
 * call: no extent, gap_area 1000, stray points ignored. */
void ppc_read_territory_args(FunctionCallInfo fcinfo, PpcInputArgs *a, int first);

/* Reads buildings (regclass, may be NULL) and building_tolerance (metres,
 * at least snap) from arguments first, first + 1. Without this call: no
 * buildings. */
void ppc_read_building_args(FunctionCallInfo fcinfo, PpcInputArgs *a, int first);

/* Reads the edges and parcels tables through SPI into the core.
 * Connects and finishes SPI itself. */
void ppc_read_input(PpcHandle *h, PpcInputArgs *a);

/* Reads the M2 options starting at argument `first` (steiner_spacing,
 * false2_max_area, junctions, branches, branches_at_postcode_boundaries_only
 * and, when with_triangles, with_triangles). */
void ppc_read_skeleton_options(FunctionCallInfo fcinfo, int first, bool with_triangles, ppc_skeleton_options *o);

/* The options of ppc_assign() and ppc_build_map() into p: the five
 * skeleton options from argument `first`, then skeletonize, two_phase and
 * split_multi (assign.c). */
void ppc_read_build_options(FunctionCallInfo fcinfo, int first, ppc_pipeline *p);
/* unreachable ('nearest' or 'null') from argument `arg` into p (assign.c). */
void ppc_read_unreachable(FunctionCallInfo fcinfo, int arg, ppc_pipeline *p);

/* A bytea copy of n bytes; a text[] of n C strings. */
bytea *ppc_bytea(const uint8_t *p, size_t n);
Datum ppc_text_array(const char *const *items, int n);

/* Emits the core's statistics as one DEBUG1 line each. */
void ppc_debug_stats(PpcHandle *h);

/* Runs the steps of p (src/core/pipeline.cpp) to its end, checking for
 * cancel between them. */
void ppc_run_pipeline(PpcHandle *h, ppc_pipeline *p);
/* A new handle, the input read into it, the steps of p run: the body of
 * ppc_faces, ppc_skeletonize and ppc_assign. */
PpcHandle *ppc_run_build(PpcInputArgs *a, ppc_pipeline *p);

/* PostGIS geometries from (E)WKB (PostGIS has no C API): what the core
 * writes is serialized directly (gserialized.c, checked once per backend
 * against PostGIS), anything else goes through PostGIS's own
 * ST_GeomFromEWKB, looked up once per call (module.c). */
typedef struct PpcGeomOut {
  FmgrInfo fn;
} PpcGeomOut;
void ppc_geom_out_init(PpcGeomOut *g);
Datum ppc_geom_from_wkb(PpcGeomOut *g, const uint8_t *wkb, size_t len);

/* ---- writing maps (owner.c) ---- */

/* The longest map (and schema) name, in bytes: an identifier. */
#define PPC_MAX_MAP_NAME (NAMEDATALEN - 1)
/* The longest postcode and the longest set of a parcel (joined with ','),
 * in bytes: region postcodes are btree keys too (at most 2,704 bytes). */
#define PPC_MAX_POSTCODE 32
#define PPC_MAX_POSTCODES 2000

/* True while ppc writes a map's rows itself (see ppc_region_rows_changed). */
extern bool ppc_storing;

/* Running as the extension's owner: only ppc's own statements, with
 * search_path = pg_catalog, pg_temp, as a security-restricted operation. */
typedef struct PpcAsOwner {
  Oid saved_user;
  int saved_sec;
  int guc_level;
  bool active;
} PpcAsOwner;
void ppc_as_owner_begin(PpcAsOwner *s);
void ppc_as_owner_end(PpcAsOwner *s);
Oid ppc_extension_owner(void);
Oid ppc_extension_namespace(void);
/* The PostGIS schema, quoted for SQL; and its OID. */
const char *ppc_postgis_schema(void);
Oid ppc_postgis_namespace(void);

Oid ppc_geometry_type(void);

/* ---- maps (owner.c) ---- */

/* A map name as given: schema (NULL: unqualified) and name, identifiers
 * (unquoted parts folded to lower case). A clear ERROR if it is none. */
typedef struct PpcMapName {
  char *schema;
  char *name;
} PpcMapName;
void ppc_parse_map_name(const char *given, PpcMapName *out);

/* A map's catalog row. */
enum { PPC_FACES = 0, PPC_EDGES = 1, PPC_REGIONS = 2, PPC_ANOMALIES = 3 };
typedef struct PpcMap {
  int64 id;
  Oid nsp;
  char name[NAMEDATALEN];
  Oid table[4]; /* PPC_FACES .. PPC_ANOMALIES */
  int32 srid;
  int64 rows_changed;
  double store_seconds[3]; /* set by ppc_map_store: rows, indexes, ANALYZE */
} PpcMap;

/* In SPI: the map a name means for the caller (schema.name, or the first
 * schema of search_path with a map of that name), with the statement's
 * snapshot; false (or an ERROR) when there is none. */
bool ppc_map_find(const char *given, PpcMap *m);
void ppc_map_find_or_error(const char *given, PpcMap *m);
/* "schema"."name", quoted as needed. */
char *ppc_map_qualified(Oid nsp, const char *name);
/* The schema a new map of that name goes to (the given schema, or the
 * first of search_path), after checking CREATE on it; *name: its name. */
Oid ppc_map_create_target(const char *given, char **name);
/* In SPI: refuses another role's map, then locks (nsp, name) for the rest
 * of the transaction (waiting for another build or drop of it). True and
 * *existing when the map exists (as committed now). */
bool ppc_map_claim(Oid nsp, const char *name, const char *given, PpcMap *existing);

/* In SPI: the stitched faces of a partitioned build from table rel
 * (face_id, source_face_id, parcel_id, postcodes, is_infrastructure, walk;
 * src/pg/stitch.c) into h's stitch, every value checked. */
void ppc_stitch_read_faces(PpcHandle *h, Oid rel);

/* What ppc.map holds besides the tables. */
typedef struct PpcMapMeta {
  int32 srid;
  Datum edges_table, parcels_table; /* text */
  Datum parameters, stats;          /* jsonb */
  double q;
  Datum extent;
  Oid extent_type;
  bool has_extent;
  double snap; /* > 0: the extent is snapped to this grid */
} PpcMapMeta;
/* A SELECT giving one kind's rows in the table's column order, with at
 * most one argument. */
typedef struct PpcRowSource {
  const char *sql;
  int nargs;
  Oid argtype;
  Datum arg;
  bool isnull;
  /* or, when set: writes the rows into the new, bare table itself (in
   * batches, without the executor); returns how many */
  uint64 (*direct)(Relation rel, int kind, int32 srid);
} PpcRowSource;
/* In SPI: new tables in nsp filled from src (as the caller), indexed and
 * analyzed, and the catalog row pointed at them (as the extension's
 * owner); old's tables are retired. counts: the rows stored per kind. */
void ppc_map_store(Oid nsp, const char *name, const PpcMap *old, const PpcMapMeta *meta, const PpcRowSource src[4],
                   uint64 counts[4], PpcMap *out);
/* In SPI: deletes the map's row and retires its tables. */
void ppc_map_retire(const PpcMap *m);
/* In SPI: drops at most `limit` retired tables that no snapshot can see
 * and nobody has locked; returns how many. */
int ppc_vacuum_retired(int limit);
#define PPC_VACUUM_PER_CALL 64
/* In SPI: runs one of ppc's own statements; an ERROR unless its result is
 * `expect`. Returns SPI_processed. */
uint64 ppc_exec_own(const char *sql, int nargs, Oid *types, Datum *values, const char *nulls, int expect);
/* search_path set for ppc's own statements, until _end(level). */
int ppc_fixed_search_path_begin(const char *path);
void ppc_fixed_search_path_end(int level);

#endif
