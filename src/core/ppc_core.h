/*
 * ppc core: the C interface between the PostgreSQL layer (src/pg, plain C)
 * and the C++ core. Every function here is noexcept: C++ exceptions are
 * caught inside and turned into a status code plus a message (and hint)
 * that the caller reads with ppc_ctx_error()/ppc_ctx_hint().
 *
 * Callbacks (interrupt, progress) are called from inside C++ frames: they
 * must not longjmp (no ereport(ERROR) escaping them).
 */
#ifndef PPC_CORE_H
#define PPC_CORE_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ppc_ctx ppc_ctx;

enum {
  PPC_OK = 0,
  PPC_EINPUT = 1,    /* bad user input: message + hint */
  PPC_ECANCEL = 2,   /* the interrupt callback asked to stop */
  PPC_ENOMEM = 3,    /* out of memory */
  PPC_EINTERNAL = 4, /* a bug or a library failure: message */
  PPC_EMEMLIMIT = 5  /* the memory ceiling was passed: message */
};

typedef int (*ppc_interrupt_fn)(void *arg);
typedef void (*ppc_progress_fn)(void *arg, const char *line);

/* NULL when out of memory. snap: grid size in metres, > 0. */
ppc_ctx *ppc_ctx_new(double snap, int report_timings);
void ppc_ctx_free(ppc_ctx *ctx);
/* Frees ctx in a thread of its own, for the error path of a large call: a
 * cancel then returns at once instead of after freeing the arrangement
 * (0.5 s at 60,000 parcels). ppc_ctx_reap() waits for that thread; it is
 * called by ppc_ctx_new() and must be called before the process exits. */
void ppc_ctx_discard(ppc_ctx *ctx);
void ppc_ctx_reap(void);
void ppc_ctx_set_callbacks(ppc_ctx *ctx, ppc_interrupt_fn interrupted, ppc_progress_fn progress, void *arg);
/* The memory ceiling: bytes the process may allocate beyond what it had at
 * this call (0: no limit); checked while the steps run, at most every 10 ms. */
void ppc_ctx_set_memory_limit(ppc_ctx *ctx, int64_t bytes);
const char *ppc_ctx_error(const ppc_ctx *ctx);
const char *ppc_ctx_hint(const ppc_ctx *ctx);
int32_t ppc_ctx_srid(const ppc_ctx *ctx);
/* Adds a statistic of the caller's (e.g. the seconds it took to read the
 * input) to those the steps record. */
int ppc_ctx_add_stat(ppc_ctx *ctx, const char *name, double value);

/* Input. wkb: (E)WKB of a LINESTRING/MULTILINESTRING (edges) or a POINT
 * (parcel location). rowref names the row in messages, e.g. "row (0,3)". */
int ppc_add_edge(ppc_ctx *ctx, const uint8_t *wkb, size_t len, const char *rowref);
int ppc_add_parcel(ppc_ctx *ctx, const char *parcel_id, const uint8_t *wkb, size_t len, const char *culture,
                   int infrastructure, const char *const *postcodes, int n_postcodes, const char *rowref);

/* The territory the map must tile (issue 16; before ppc_run_load): an
 * (E)WKB POLYGON or MULTIPOLYGON, valid, in the SRID of the edges. Faces
 * outside it are removed; land inside it without parcel becomes faces. */
int ppc_add_extent(ppc_ctx *ctx, const uint8_t *wkb, size_t len, const char *rowref);
/* gap_area: faces without parcel of at least this many m² are split like
 * infrastructure (0: none; default 1000). keep_stray_points: a
 * non-infrastructure parcel's location point in a face with an
 * infrastructure parcel's point counts for it (default 0: ignored,
 * reported as point_in_infrastructure). */
int ppc_set_territory_options(ppc_ctx *ctx, double gap_area, int keep_stray_points);

/* A partition of a partitioned build (docs/partitioned.md; before
 * ppc_run_load). The local origin: the 1 km block below (min_x, min_y), the
 * smallest coordinates of the whole input, so that every partition builds
 * with the serial build's origin. The frame: the partition's halo box, in
 * the edges' units; open_sides (bit 0 west, 1 south, 2 east, 3 north) are
 * sides beyond every edge of the whole input: a face reaching one is the
 * map's outside. Own parcels: the partition's parcel ids (the others read
 * only classify the halo's faces). */
int ppc_set_origin_below(ppc_ctx *ctx, double min_x, double min_y);
int ppc_set_partition_frame(ppc_ctx *ctx, double x0, double y0, double x1, double y1, int open_sides);
int ppc_add_own_parcel(ppc_ctx *ctx, const char *parcel_id);
/* After M1 (and M2): the faces the partition owns, and the own parcels
 * whose faces reach the frame (the halo must grow past the box given). */
int ppc_run_partition(ppc_ctx *ctx);
/* ppc_face_row (below) with the keys the stitch orders the faces by; its
 * ids, parent and region are the partition build's own. */
typedef struct ppc_partition_face ppc_partition_face;
typedef struct ppc_partition_need {
  const char *parcel_id;
  double x0, y0, x1, y1; /* the box the halo must grow past */
} ppc_partition_need;
size_t ppc_partition_face_count(const ppc_ctx *ctx);
void ppc_partition_face_get(const ppc_ctx *ctx, size_t i, ppc_partition_face *out);
size_t ppc_partition_need_count(const ppc_ctx *ctx);
void ppc_partition_need_get(const ppc_ctx *ctx, size_t i, ppc_partition_need *out);
/* The boundary of owned face i as halfedge walks (stitch.h, append_walk):
 * per boundary cycle its number of vertices k, then k (x, y, kind) triples
 * in local grid units of the shared origin, the face on the left, kind the
 * EdgeKind of the halfedge to the next vertex. Valid until ppc_ctx_free. */
const double *ppc_partition_face_walk(const ppc_ctx *ctx, size_t i, size_t *n);

/* The stitch of a partitioned build (stitch.h): the stitched faces in id
 * order with their walks, then M3 and M4 on them. Results: the regions
 * (ppc_region_get) and per face its postcode, round and region. */
int ppc_stitch_begin(ppc_ctx *ctx, int32_t srid, double min_x, double min_y);
int ppc_stitch_add_face(ppc_ctx *ctx, int32_t face_id, int32_t source_face_id, const char *parcel_id,
                        int32_t n_postcodes, const char *const *postcodes, int is_infrastructure, const double *walk,
                        size_t n_walk);
/* nearest: as ppc_run_assign's. */
int ppc_run_stitch(ppc_ctx *ctx, int nearest);
/* After ppc_run_stitch: the map's edge rows (ppc_edge_count, ppc_edge_get),
 * as ppc_prepare_edges gives the serial map's. */
int ppc_stitch_prepare_edges(ppc_ctx *ctx);
typedef struct ppc_stitch_face {
  int32_t face_id;
  int32_t n_postcodes;
  const char *const *postcodes;
  int32_t iteration; /* -1: none */
  double q;
  int32_t region_id;
} ppc_stitch_face;
size_t ppc_stitch_face_count(const ppc_ctx *ctx);
void ppc_stitch_face_get(const ppc_ctx *ctx, size_t i, ppc_stitch_face *out);

/* M1: build the arrangement and attach parcels to faces. */
int ppc_run_load(ppc_ctx *ctx);
/* The same; locate 0: the parcels' points are not located (ppc_voronoi_map). */
int ppc_run_load_located(ppc_ctx *ctx, int locate);

/* Recommendation 3 (option): split every face with k > 1 postcodes into k
 * parts of equal area, one postcode each (see split.h). After M1, before M2. */
int ppc_run_split_multi(ppc_ctx *ctx);

/* ppc_voronoi_map (voronoi_cells.h): after M1 on the Voronoi cells' lines
 * with the clip as extent, the pieces of cells without their site take the
 * nearest site's postcodes; only the address points' anomalies stay. */
int ppc_run_voronoi_cells(ppc_ctx *ctx);

/* M2: skeletonize and split infrastructure faces. */
typedef enum ppc_junctions {
  PPC_JUNCTIONS_DELUCIA_BLACK = 0, /* the paper's centroid rule in 0-triangles */
  PPC_JUNCTIONS_JONES = 1          /* the best-aligned pair joined, the third to its middle */
} ppc_junctions;
typedef enum ppc_branches {
  PPC_BRANCHES_NONE = 0,
  PPC_BRANCHES_SHORTEST_EDGE = 1, /* S2.4.2: the node's shortest triangle edge to its midpoint */
  PPC_BRANCHES_CLOSEST = 2        /* S2.4.2 (better): to the closest skeleton point */
} ppc_branches;
typedef struct ppc_skeleton_options {
  double steiner_spacing;  /* metres, 0: none */
  double false2_max_area;  /* square metres, 0: off */
  ppc_junctions junctions;
  ppc_branches branches;
  int branches_at_postcode_boundaries_only;
  int keep_triangles;
  int force_sweep; /* 1: split the faces by one sweep even where in place works (tests) */
  int no_rows;     /* 1: keep no skeleton rows (ppc_skeleton_count() is 0), for a build that stores only the map */
} ppc_skeleton_options;

int ppc_run_skeletonize(ppc_ctx *ctx, const ppc_skeleton_options *opt);

typedef struct ppc_skeleton_row {
  int32_t source_face_id; /* the M1 face */
  const char *kind;       /* "skeleton", "branch", "triangle" */
  int32_t triangle_type;  /* 0..3, 4 ignored false 2-triangle; -1 for branches */
  const uint8_t *wkb;
  size_t wkb_len;
} ppc_skeleton_row;

/* Skeleton segments, branches and (when kept) triangles of the last M2 run. */
size_t ppc_skeleton_count(const ppc_ctx *ctx);
void ppc_skeleton_get(const ppc_ctx *ctx, size_t i, ppc_skeleton_row *out);

/* M3 and M4. ppc_run_assign, then ppc_prepare_faces + ppc_prepare_edges
 * (the face map), then ppc_run_merge (which consumes the face map and frees
 * the arrangement: only the rows remain). */
/* nearest: groups of faces region growing cannot reach take the postcode
 * of the nearest face with one (0: they keep none). */
int ppc_run_assign(ppc_ctx *ctx, int nearest);
/* After ppc_run_assign: connected regions (ppc::connect_parts, assign.h). */
int ppc_run_connect_parts(ppc_ctx *ctx);
/* Which faces are infrastructure (infrastructure_shape.h), before the
 * parcels are added: 0 by culture code (the default), 1 by shape (the
 * codes are kept only to measure against), 2 both.
 * ppc_run_infrastructure_by_shape, after M1, classifies. */
int ppc_set_infrastructure_mode(ppc_ctx *ctx, int mode);
int ppc_run_infrastructure_by_shape(ppc_ctx *ctx);
/* Building footprints (buildings.h; the paper's recommendation 5): an
 * (E)WKB POLYGON or MULTIPOLYGON in the SRID of the edges, already shrunk
 * by the tolerance (empty: ignored), added after the edges, before M1.
 * building_id names it in the anomalies. ppc_run_buildings, after M2 and
 * before M3, holds together the faces each footprint reaches into. */
int ppc_add_building(ppc_ctx *ctx, const char *building_id, const uint8_t *wkb, size_t len, const char *rowref);
int ppc_run_buildings(ppc_ctx *ctx);
/* Phase 1 of the two-phase merge: assign among non-infrastructure faces only. */
int ppc_run_assign_phase1(ppc_ctx *ctx);
int ppc_prepare_edges(ppc_ctx *ctx);
int ppc_run_merge(ppc_ctx *ctx);

typedef struct ppc_edge_row {
  int32_t left_face, right_face; /* 0: outside */
  const char *kind;              /* "boundary", "skeleton" or "split" */
  const uint8_t *wkb;
  size_t wkb_len;
} ppc_edge_row;
size_t ppc_edge_count(const ppc_ctx *ctx);
void ppc_edge_get(const ppc_ctx *ctx, size_t i, ppc_edge_row *out);

typedef struct ppc_region_row {
  int32_t region_id;
  int32_t n_postcodes;
  const char *const *postcodes;
  int32_t n_faces, n_addressed, n_assigned, n_parts;
  double q, area;
  const uint8_t *wkb;
  size_t wkb_len;
} ppc_region_row;
size_t ppc_region_count(const ppc_ctx *ctx);
void ppc_region_get(const ppc_ctx *ctx, size_t i, ppc_region_row *out);
double ppc_map_q(const ppc_ctx *ctx);

/* Results, valid until ppc_ctx_free. Call ppc_prepare_faces after the last step. */
typedef struct ppc_face_row {
  int32_t face_id;
  const char *parcel_id; /* NULL: none */
  const char *culture;   /* NULL: none */
  int32_t n_postcodes;
  const char *const *postcodes;
  int is_infrastructure;
  const char *origin;
  int32_t iteration; /* -1: none */
  int32_t parent;    /* 0: none */
  int32_t source_face_id; /* the M1 face this face is (a part of) */
  double q;               /* 1/sqrt(iteration+1), 0 without postcode */
  double area;
  const uint8_t *wkb;
  size_t wkb_len;
  int32_t region_id; /* its region (ppc_region_get), 0: none or before ppc_run_merge */
} ppc_face_row;

typedef struct ppc_anomaly_row {
  const char *kind;
  const char *parcel_id; /* NULL: none */
  int32_t face_id;       /* 0: none */
  const char *detail;
  const uint8_t *wkb; /* NULL: none */
  size_t wkb_len;
} ppc_anomaly_row;

struct ppc_partition_face {
  ppc_face_row face;
  double key[5];    /* the face's id key: minx, miny, area, nx, ny (local grid units; area m2) */
  double m1_key[5]; /* the same for the M1 face it is (a part of) */
};

/* After ppc_run_partition: the build's anomalies that are the partition's
 * to report: those naming an M1 face of which it returns faces (has_m1_key:
 * that face's key, as ppc_partition_face's m1_key; the row's face_id is the
 * partition's own), those of an own parcel without face, and those with
 * only a geometry (crossings, dangling edges: the caller keeps them where
 * they meet a face the partition returns). Build-wide counts (without
 * geometry, parcel or face) are not the partition's. */
typedef struct ppc_partition_anomaly {
  ppc_anomaly_row row;
  int has_m1_key;
  double m1_key[5];
} ppc_partition_anomaly;
size_t ppc_partition_anomaly_count(const ppc_ctx *ctx);
void ppc_partition_anomaly_get(const ppc_ctx *ctx, size_t i, ppc_partition_anomaly *out);

int ppc_prepare_faces(ppc_ctx *ctx);
size_t ppc_face_count(const ppc_ctx *ctx);
void ppc_face_get(const ppc_ctx *ctx, size_t i, ppc_face_row *out);
size_t ppc_anomaly_count(const ppc_ctx *ctx);
void ppc_anomaly_get(const ppc_ctx *ctx, size_t i, ppc_anomaly_row *out);

/* ppc_edges_from_polygons (polygon_edges.h): the boundary edges of parcel
 * polygons, noded, node to node, and the gaps and overlaps between them.
 * wkb: (E)WKB POLYGON or MULTIPOLYGON, valid. */
int ppc_add_polygon(ppc_ctx *ctx, const uint8_t *wkb, size_t len, const char *rowref);
typedef struct ppc_polygon_edges_summary {
  size_t polygons, rings, segments, duplicates, crossings, faces, gaps, overlaps, inconsistent;
  double gap_area, overlap_area;
} ppc_polygon_edges_summary;
int ppc_run_polygon_edges(ppc_ctx *ctx, ppc_polygon_edges_summary *out);
size_t ppc_polygon_edge_count(const ppc_ctx *ctx);
/* EWKB LINESTRING of edge i (0-based, in a canonical order). */
void ppc_polygon_edge_get(const ppc_ctx *ctx, size_t i, const uint8_t **wkb, size_t *len);
size_t ppc_stat_count(const ppc_ctx *ctx);
void ppc_stat_get(const ppc_ctx *ctx, size_t i, const char **name, double *value);

/* The steps in order (pipeline.cpp): a build runs ppc_pipeline_step()
 * until *more is 0; the table there decides which steps a target needs
 * (two_phase also means branches at postcode boundaries only; a build that
 * goes on to assignment keeps no skeleton rows). Callers may poll for
 * cancel and report progress between steps. */
typedef enum ppc_target {
  PPC_UNTIL_FACES = 1,    /* M1 and the face rows (ppc_faces) */
  PPC_UNTIL_SKELETON = 2, /* + M2 (ppc_skeletonize) */
  PPC_UNTIL_ASSIGN = 3,   /* + M3 (ppc_assign) */
  PPC_UNTIL_MAP = 4       /* + the edge rows and M4 (ppc_build_map) */
} ppc_target;

typedef struct ppc_pipeline {
  ppc_target until;
  int skeletonize; /* M2 (from PPC_UNTIL_SKELETON) */
  int two_phase;   /* recommendation 1 (from PPC_UNTIL_ASSIGN) */
  int split_multi; /* recommendation 3 (from PPC_UNTIL_ASSIGN) */
  int unreachable_null; /* 1: faces region growing cannot reach keep no postcode (default 0: the nearest face's) */
  int connect_parts;    /* 1: after M3, faces without address move where that joins region parts (assign.h) */
  int voronoi;          /* 1: the input is Voronoi cells and their sites (ppc_run_voronoi_cells after M1) */
  int partition;        /* 1: a partition's build (ppc_run_partition after M2; until PPC_UNTIL_SKELETON) */
  int buildings;        /* 1: building footprints were added (ppc_add_building): ppc_run_buildings before M3 */
  int infrastructure_by_shape; /* 1: ppc_run_infrastructure_by_shape after M1 (ppc_set_infrastructure_mode 1 or 2) */
  ppc_skeleton_options skeleton;
  int next; /* the next step: set by ppc_pipeline_init, advanced by ppc_pipeline_step */
} ppc_pipeline;

/* Defaults: M2 on where the target has it, Jones junctions, closest-point
 * branches, Steiner points every 25 m. */
void ppc_pipeline_init(ppc_pipeline *p, ppc_target until);
/* Runs the next step; *step names it ("M1 load", ...), *more says whether
 * another follows. A failed step returns its status (PPC_OK otherwise). */
int ppc_pipeline_step(ppc_ctx *ctx, ppc_pipeline *p, int *more, const char **step);

/* Batch reverse geocoding over a stored map's regions (locate.h): add every
 * region (EWKB POLYGON or MULTIPOLYGON, region_id > 0; PPC_EINPUT
 * otherwise), build once, then find: the region containing (x, y), 0
 * outside every region, -1 on an internal failure. A point on a boundary:
 * the lowest region id it touches; inside several (overlapping) regions,
 * or rows with the same id: the lowest id. The build bounds its index by
 * half the context's memory ceiling, at most 256 MiB (a coarser grid when
 * needed); PPC_EMEMLIMIT if even the coarsest does not fit. */
int ppc_locator_add_region(ppc_ctx *ctx, int32_t region_id, const uint8_t *wkb, size_t len, const char *rowref);
int ppc_locator_build(ppc_ctx *ctx);
int32_t ppc_locator_find(ppc_ctx *ctx, double x, double y);
void ppc_locator_stats(const ppc_ctx *ctx, size_t *edges, size_t *cells, size_t *uniform_cells, size_t *bytes);

#ifdef __cplusplus
}
#endif

#endif /* PPC_CORE_H */
