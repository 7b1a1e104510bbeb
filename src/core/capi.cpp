// The C interface of the core: the one place where C++ exceptions stop.
#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <cmath>
#include <thread>
#include <memory>
#include <new>
#include <string>
#include <unordered_set>
#include <vector>

#include "assign.h"
#include "buildings.h"
#include "infrastructure_shape.h"
#include "load.h"
#include "locate.h"
#include "merge.h"
#include "model.h"
#include "output.h"
#include "partition.h"
#include "polygon_edges.h"
#include "skeletonize.h"
#include "split_multi_postcode.h"
#include "stitch.h"
#include "voronoi_cells.h"
#include "wkb.h"
#include "ppc_core.h"

struct ppc_ctx {
  ppc::Model model;
  ppc::Loader loader{model};
  std::string error, hint;
  // results
  ppc::FaceRows faces;
  std::vector<std::vector<const char*>> code_postcodes;  // Model::codes as C strings
  struct SkelRow {
    int32_t source_id;
    const char* kind;
    int32_t type;
    std::vector<uint8_t> wkb;
  };
  std::vector<SkelRow> skeleton;
  bool ids_frozen = false;
  ppc::EdgeRows edges;
  ppc::MergeResult merged;
  std::vector<std::vector<uint8_t>> region_wkb;
  std::vector<std::vector<const char*>> region_postcodes;
  std::vector<int32_t> region_of_code;  // postcode set + 1 -> region id (1-based), 0 none
  ppc::RegionLocator locator;
  // a partition of a partitioned build (partition.h)
  std::unordered_set<std::string> own;
  std::vector<ppc::FaceKey> m1_keys;
  ppc::PartitionResult partition;
  ppc::FaceRows partition_rows;        // every face's row, by the partition's face id
  std::vector<size_t> partition_row_of;  // per owned face (partition.faces): its row
  std::vector<double> partition_walks;   // the owned faces' walks, one after the other
  std::vector<size_t> partition_walk_at;  // per owned face: where its walk starts (and one past the last)
  std::vector<std::pair<size_t, int32_t>> partition_anomalies;  // (anomaly, M1 face index or -1) the partition reports
  std::unique_ptr<ppc::Stitch> stitch;   // the stitch of a partitioned build
  // ppc_edges_from_polygons
  ppc::PolygonEdges polygons{model};
  ppc::RowSet<ppc::WkbRef> polygon_edges;
};

namespace {

// The public ids of the M1 faces, frozen before the first step that splits
// faces (rows name the M1 face each part comes from).
void freeze_m1_ids(ppc_ctx* ctx) {
  if (ctx->ids_frozen) return;
  ppc::assign_face_ids(ctx->model);
  ppc::freeze_source_ids(ctx->model);
  if (ctx->model.frame.on) ctx->m1_keys = ppc::m1_face_keys(ctx->model);
  ctx->ids_frozen = true;
}

template <class F>
int guarded(ppc_ctx* c, F&& f) noexcept {
  try {
    c->error.clear();
    c->hint.clear();
    f();
    return PPC_OK;
  } catch (const ppc::InputError& e) {
    try {
      c->error = e.what();
      c->hint = e.hint();
    } catch (...) {
    }
    return PPC_EINPUT;
  } catch (const ppc::Cancelled&) {
    return PPC_ECANCEL;
  } catch (const ppc::MemoryLimit& e) {
    try {
      c->error = e.what();
    } catch (...) {
    }
    return PPC_EMEMLIMIT;
  } catch (const std::bad_alloc&) {
    return PPC_ENOMEM;
  } catch (const std::exception& e) {
    try {
      c->error = e.what();
    } catch (...) {
    }
    return PPC_EINTERNAL;
  } catch (...) {
    try {
      c->error = "unknown C++ exception";
    } catch (...) {
    }
    return PPC_EINTERNAL;
  }
}

// A face row for the C side (ppc_face_get, ppc_partition_face_get).
void face_row_out(const ppc_ctx* ctx, const ppc::FaceRow& r, ppc_face_row* out) {
  out->face_id = r.id;
  out->parcel_id = r.parcel_id.empty() ? nullptr : r.parcel_id.c_str();
  out->culture = r.culture.empty() ? nullptr : r.culture.c_str();
  if (r.code >= 0) {
    const std::vector<const char*>& pcs = ctx->code_postcodes[static_cast<size_t>(r.code)];
    out->n_postcodes = static_cast<int32_t>(pcs.size());
    out->postcodes = pcs.data();
  } else {
    out->n_postcodes = 0;
    out->postcodes = nullptr;
  }
  out->is_infrastructure = r.infrastructure;
  out->origin = ppc::face_origin_name(r.origin);
  out->iteration = r.iteration;
  out->parent = r.parent;
  out->source_face_id = r.source_id;
  out->q = r.q;
  out->area = r.area;
  out->wkb = r.wkb.data();
  out->wkb_len = r.wkb.size();
  const size_t c = static_cast<size_t>(r.code + 1);
  out->region_id = c < ctx->region_of_code.size() ? ctx->region_of_code[c] : 0;
}

// The regions' rows (ppc_region_get) from ctx->merged.
void region_rows(ppc_ctx* ctx) {
  ppc::Stopwatch sw;
  ppc::WkbWriter w(ctx->model.srid);
  ctx->region_wkb.clear();
  ctx->region_postcodes.clear();
  ctx->region_of_code.assign(ctx->model.codes.size() + 1, 0);
  for (size_t i = 0; i < ctx->merged.regions.size(); ++i)
    ctx->region_of_code[static_cast<size_t>(ctx->merged.regions[i].code + 1)] = static_cast<int32_t>(i + 1);
  size_t seen = 0;
  for (ppc::Region& r : ctx->merged.regions) {
    if ((++seen & 255) == 0) ctx->model.poll();
    ctx->region_wkb.push_back(w.multipolygon(r.geom));
    ctx->region_postcodes.emplace_back();
    if (r.code >= 0)
      for (const std::string& pc : ctx->model.codes[r.code]) ctx->region_postcodes.back().push_back(pc.c_str());
    ppc::MultiPolygon().swap(r.geom);  // written as WKB
  }
  ctx->model.stat("seconds_rows_regions", sw.seconds());
}

}  // namespace

extern "C" {

ppc_ctx* ppc_ctx_new(double snap, int report_timings) {
  ppc_ctx_reap();  // the last failed call's context is gone before this one measures memory
  try {
    ppc_ctx* c = new ppc_ctx();
    c->model.snap = snap;
    c->model.report_timings = report_timings != 0;
    return c;
  } catch (...) {
    return nullptr;
  }
}

void ppc_ctx_free(ppc_ctx* ctx) { delete ctx; }

namespace {
// The thread freeing the context of the last failed call (ppc_ctx_discard);
// never destroyed, so that no static destructor can meet it running.
std::thread* reaper = nullptr;
}  // namespace

void ppc_ctx_reap(void) {
  if (reaper == nullptr) return;
  try {
    reaper->join();
  } catch (...) {  // (join cannot fail on a joinable thread; never throw into C)
    try {
      reaper->detach();
    } catch (...) {
      return;  // keep it: deleting a joinable std::thread would terminate
    }
  }
  delete reaper;
  reaper = nullptr;
}

void ppc_ctx_discard(ppc_ctx* ctx) {
  if (ctx == nullptr) return;
  ppc_ctx_reap();  // at most one context is being freed at a time
  // The thread touches nothing but the context's own C++ objects (malloc,
  // GMP, CGAL's atomic reference counts); it blocks every signal so that
  // they keep going to the caller's thread.
  sigset_t all, old;
  sigfillset(&all);
  bool started = false;
  if (pthread_sigmask(SIG_BLOCK, &all, &old) == 0) {
    try {
      reaper = new std::thread([ctx] { delete ctx; });
      started = true;
    } catch (...) {
      reaper = nullptr;
    }
    pthread_sigmask(SIG_SETMASK, &old, nullptr);
  }
  if (!started) delete ctx;
}

void ppc_ctx_set_callbacks(ppc_ctx* ctx, ppc_interrupt_fn interrupted, ppc_progress_fn progress, void* arg) {
  try {
    if (interrupted) ctx->model.interrupted = [interrupted, arg] { return interrupted(arg) != 0; };
    if (progress) ctx->model.progress = [progress, arg](const std::string& s) { progress(arg, s.c_str()); };
  } catch (...) {
  }
}

void ppc_ctx_set_memory_limit(ppc_ctx* ctx, int64_t bytes) { ctx->model.set_memory_limit(bytes); }

const char* ppc_ctx_error(const ppc_ctx* ctx) { return ctx->error.c_str(); }
const char* ppc_ctx_hint(const ppc_ctx* ctx) { return ctx->hint.c_str(); }
int32_t ppc_ctx_srid(const ppc_ctx* ctx) { return ctx->model.srid; }

int ppc_ctx_add_stat(ppc_ctx* ctx, const char* name, double value) {
  return guarded(ctx, [&] { ctx->model.stat(name, value); });
}

int ppc_add_edge(ppc_ctx* ctx, const uint8_t* wkb, size_t len, const char* rowref) {
  return guarded(ctx, [&] { ctx->loader.add_edge(wkb, len, rowref ? rowref : "?"); });
}

int ppc_add_parcel(ppc_ctx* ctx, const char* parcel_id, const uint8_t* wkb, size_t len, const char* culture,
                   int infrastructure, const char* const* postcodes, int n_postcodes, const char* rowref) {
  return guarded(ctx, [&] {
    ppc::Parcel p;
    p.id = parcel_id;
    if (culture) p.culture = culture;
    p.coded_infrastructure = infrastructure != 0;
    p.infrastructure = p.coded_infrastructure && ctx->model.infrastructure_mode != 1;
    for (int i = 0; i < n_postcodes; ++i)
      if (postcodes[i] && postcodes[i][0]) p.postcodes.emplace_back(postcodes[i]);
    p.rowref = rowref ? rowref : "?";
    ctx->loader.add_parcel(std::move(p), wkb, len);
  });
}

int ppc_add_extent(ppc_ctx* ctx, const uint8_t* wkb, size_t len, const char* rowref) {
  return guarded(ctx, [&] { ctx->loader.add_extent(wkb, len, rowref ? rowref : "the extent"); });
}

int ppc_set_territory_options(ppc_ctx* ctx, double gap_area, int keep_stray_points) {
  return guarded(ctx, [&] {
    if (!(gap_area >= 0) || !std::isfinite(gap_area))
      throw ppc::InputError("gap_area must be a finite number of square metres, 0 or more",
                            "0 leaves every face without parcel to M3; the default is 1000.");
    ctx->model.gap_area = gap_area;
    ctx->model.keep_stray_points = keep_stray_points != 0;
  });
}

int ppc_set_origin_below(ppc_ctx* ctx, double min_x, double min_y) {
  return guarded(ctx, [&] {
    ppc::Model& m = ctx->model;
    m.ox = ppc::grid_origin(ppc::snap_to_grid(min_x, m.snap));
    m.oy = ppc::grid_origin(ppc::snap_to_grid(min_y, m.snap));
    m.origin_fixed = true;
  });
}

int ppc_set_partition_frame(ppc_ctx* ctx, double x0, double y0, double x1, double y1, int open_sides) {
  return guarded(ctx, [&] {
    ppc::Model& m = ctx->model;
    if (!(x0 < x1) || !(y0 < y1) || !std::isfinite(x0) || !std::isfinite(y0) || !std::isfinite(x1) ||
        !std::isfinite(y1) || open_sides < 0 || open_sides > 15)
      throw ppc::InputError("the partition's frame must be a box with x0 < x1 and y0 < y1 and open sides 0 to 15",
                            "This is an internal argument of the partitioned build (docs/partitioned.md).");
    m.frame.on = true;
    m.frame.x0 = ppc::snap_to_grid(x0, m.snap), m.frame.y0 = ppc::snap_to_grid(y0, m.snap);
    m.frame.x1 = ppc::snap_to_grid(x1, m.snap), m.frame.y1 = ppc::snap_to_grid(y1, m.snap);
    m.frame.open = open_sides;
  });
}

int ppc_add_own_parcel(ppc_ctx* ctx, const char* parcel_id) {
  return guarded(ctx, [&] { ctx->own.insert(parcel_id ? parcel_id : ""); });
}

int ppc_run_partition(ppc_ctx* ctx) {
  return guarded(ctx, [&] {
    ppc::Model& m = ctx->model;
    // Snap rounding depends on every crossing's hot pixel: not shown local
    // yet (docs/partitioned.md), so a partition refuses input that needs it.
    const double crossings = m.stat_or("crossings_snap_rounded", 0);
    if (crossings > 0)
      throw ppc::InputError("the edges cross between grid points " + std::to_string(static_cast<long long>(crossings)) +
                                (crossings == 1 ? " time" : " times") +
                                " in this partition's halo; a partitioned build needs noded edges",
                            "Node the edges first (ppc_edges_from_polygons for polygon parcels, or ST_Node), or "
                            "build without partition_column.");
    freeze_m1_ids(ctx);  // (a partition without M2: the faces are the M1 faces)
    ctx->partition = ppc::partition_select(m, ctx->m1_keys, ctx->own);
    ppc::assign_face_ids(m);  // (ids of this partition: the rows are found by them)
    ctx->partition_rows = ppc::face_rows(m);
    ctx->partition_row_of.clear();
    for (const ppc::PartitionFace& pf : ctx->partition.faces)
      ctx->partition_row_of.push_back(static_cast<size_t>(m.faces[static_cast<size_t>(pf.face)].id - 1));
    // the owned faces' boundaries for the stitch: each cycle as CGAL keeps
    // it, the face on the left (the halfedges' next is M4's turn)
    {
      std::vector<ppc::Arrangement::Face_const_handle> handle(m.faces.size());
      for (auto f = m.arr.faces_begin(); f != m.arr.faces_end(); ++f)
        if (f->data().info >= 0) handle[static_cast<size_t>(f->data().info)] = f;
      std::vector<double>& w = ctx->partition_walks;
      w.clear();
      ctx->partition_walk_at.clear();
      for (const ppc::PartitionFace& pf : ctx->partition.faces) {
        m.poll();
        ctx->partition_walk_at.push_back(w.size());
        ppc::append_walk(handle[static_cast<size_t>(pf.face)], w);
      }
      ctx->partition_walk_at.push_back(w.size());
    }
    // the anomalies that are the partition's (ppc_partition_anomaly_get)
    ctx->partition_anomalies = ppc::partition_anomalies(m, ctx->partition, ctx->own);
    m.stat("partition_complete_m1_faces", double(ctx->partition.complete_m1_faces));
    m.stat("partition_owned_m1_faces", double(ctx->partition.owned_m1_faces));
    m.stat("partition_shared_faces", double(ctx->partition.shared_faces));
    m.stat("partition_needs", double(ctx->partition.needs.size()));
    const auto& codes = m.codes;
    ctx->code_postcodes.assign(codes.size(), {});
    for (size_t k = 0; k < codes.size(); ++k)
      for (const std::string& pc : codes[k]) ctx->code_postcodes[k].push_back(pc.c_str());
  });
}

size_t ppc_partition_face_count(const ppc_ctx* ctx) { return ctx->partition_row_of.size(); }

void ppc_partition_face_get(const ppc_ctx* ctx, size_t i, ppc_partition_face* out) {
  const ppc::PartitionFace& pf = ctx->partition.faces[i];
  face_row_out(ctx, ctx->partition_rows[ctx->partition_row_of[i]], &out->face);
  for (int k = 0; k < 2; ++k) {
    const ppc::FaceKey& key = k == 0 ? pf.key : pf.m1_key;
    double* d = k == 0 ? out->key : out->m1_key;
    d[0] = key.minx, d[1] = key.miny, d[2] = key.area, d[3] = key.nx, d[4] = key.ny;
  }
}

size_t ppc_partition_anomaly_count(const ppc_ctx* ctx) { return ctx->partition_anomalies.size(); }

void ppc_partition_anomaly_get(const ppc_ctx* ctx, size_t i, ppc_partition_anomaly* out) {
  const auto& [k, s1] = ctx->partition_anomalies[i];
  ppc_anomaly_get(ctx, k, &out->row);
  out->has_m1_key = s1 >= 0;
  for (double& d : out->m1_key) d = 0;
  if (s1 >= 0) {
    const ppc::FaceKey& key = ctx->m1_keys[static_cast<size_t>(s1)];
    out->m1_key[0] = key.minx, out->m1_key[1] = key.miny, out->m1_key[2] = key.area, out->m1_key[3] = key.nx,
    out->m1_key[4] = key.ny;
  }
}

const double* ppc_partition_face_walk(const ppc_ctx* ctx, size_t i, size_t* n) {
  *n = ctx->partition_walk_at[i + 1] - ctx->partition_walk_at[i];
  return ctx->partition_walks.data() + ctx->partition_walk_at[i];
}

int ppc_stitch_prepare_edges(ppc_ctx* ctx) {
  return guarded(ctx, [&] {
    if (!ctx->stitch) throw std::logic_error("ppc_stitch_prepare_edges before ppc_stitch_begin");
    ppc::Stopwatch sw;
    ctx->edges = ctx->stitch->edge_rows();
    ctx->model.stat("seconds_rows_edges", sw.seconds());
  });
}

int ppc_stitch_begin(ppc_ctx* ctx, int32_t srid, double min_x, double min_y) {
  return guarded(ctx, [&] {
    ppc::Model& m = ctx->model;
    if (ctx->stitch || !m.faces.empty()) throw std::logic_error("ppc_stitch_begin: the context is in use");
    m.srid = srid;
    m.ox = ppc::grid_origin(ppc::snap_to_grid(min_x, m.snap));
    m.oy = ppc::grid_origin(ppc::snap_to_grid(min_y, m.snap));
    m.origin_fixed = true;
    ctx->ids_frozen = true;  // the stitched faces come with their M1 ids (anomalies name those)
    ctx->stitch = std::make_unique<ppc::Stitch>(m);
  });
}

int ppc_stitch_add_face(ppc_ctx* ctx, int32_t face_id, int32_t source_face_id, const char* parcel_id,
                        int32_t n_postcodes, const char* const* postcodes, int is_infrastructure, const double* walk,
                        size_t n_walk) {
  return guarded(ctx, [&] {
    if (!ctx->stitch) throw std::logic_error("ppc_stitch_add_face before ppc_stitch_begin");
    std::vector<std::string> pcs;
    for (int32_t i = 0; i < n_postcodes; ++i)
      if (postcodes[i]) pcs.emplace_back(postcodes[i]);
    ctx->stitch->add_face(face_id, source_face_id, parcel_id ? parcel_id : "", std::move(pcs), is_infrastructure != 0,
                          walk, n_walk);
  });
}

int ppc_run_stitch(ppc_ctx* ctx, int nearest) {
  return guarded(ctx, [&] {
    if (!ctx->stitch) throw std::logic_error("ppc_run_stitch before ppc_stitch_begin");
    if (ctx->stitch->faces() == 0)
      throw ppc::InputError("the partitioned build has no face to stitch",
                            "Check that the edges enclose faces and that the parcels' points lie in them.");
    ctx->merged = ctx->stitch->run(nearest != 0);
    region_rows(ctx);
    const auto& codes = ctx->model.codes;
    ctx->code_postcodes.assign(codes.size(), {});
    for (size_t k = 0; k < codes.size(); ++k)
      for (const std::string& pc : codes[k]) ctx->code_postcodes[k].push_back(pc.c_str());
  });
}

size_t ppc_stitch_face_count(const ppc_ctx* ctx) { return ctx->stitch ? ctx->model.faces.size() : 0; }

void ppc_stitch_face_get(const ppc_ctx* ctx, size_t i, ppc_stitch_face* out) {
  const ppc::FaceInfo& f = ctx->model.faces[i];
  out->face_id = f.id;
  if (f.code >= 0) {
    const std::vector<const char*>& pcs = ctx->code_postcodes[static_cast<size_t>(f.code)];
    out->n_postcodes = static_cast<int32_t>(pcs.size());
    out->postcodes = pcs.data();
  } else {
    out->n_postcodes = 0;
    out->postcodes = nullptr;
  }
  out->iteration = f.iteration;
  out->q = ppc::face_quality(f);
  const size_t c = static_cast<size_t>(f.code + 1);
  out->region_id = c < ctx->region_of_code.size() ? ctx->region_of_code[c] : 0;
}

size_t ppc_partition_need_count(const ppc_ctx* ctx) { return ctx->partition.needs.size(); }

void ppc_partition_need_get(const ppc_ctx* ctx, size_t i, ppc_partition_need* out) {
  const ppc::PartitionNeed& n = ctx->partition.needs[i];
  const ppc::Model& m = ctx->model;
  out->parcel_id = n.parcel_id.c_str();
  out->x0 = double(n.x0) * m.snap, out->y0 = double(n.y0) * m.snap;
  out->x1 = double(n.x1) * m.snap, out->y1 = double(n.y1) * m.snap;
}

int ppc_run_load(ppc_ctx* ctx) { return ppc_run_load_located(ctx, 1); }

int ppc_run_load_located(ppc_ctx* ctx, int locate) {
  return guarded(ctx, [&] {
    ctx->model.locate_parcels = locate != 0;
    ctx->loader.build();
  });
}

int ppc_run_voronoi_cells(ppc_ctx* ctx) {
  return guarded(ctx, [&] { (void)ppc::label_voronoi_cells(ctx->model); });
}

int ppc_run_split_multi(ppc_ctx* ctx) {
  return guarded(ctx, [&] {
    freeze_m1_ids(ctx);
    ppc::split_multi_postcode_faces(ctx->model);
  });
}

int ppc_run_skeletonize(ppc_ctx* ctx, const ppc_skeleton_options* o) {
  return guarded(ctx, [&] {
    ppc::Model& m = ctx->model;
    freeze_m1_ids(ctx);
    ppc::SkeletonOptions opt;
    opt.steiner_spacing = o->steiner_spacing;
    opt.false2_max_area = o->false2_max_area;
    opt.junctions = o->junctions == PPC_JUNCTIONS_JONES ? ppc::Junctions::Jones : ppc::Junctions::DeLuciaBlack;
    opt.branches = o->branches == PPC_BRANCHES_NONE            ? ppc::Branches::None
                   : o->branches == PPC_BRANCHES_SHORTEST_EDGE ? ppc::Branches::ShortestEdge
                                      : ppc::Branches::ClosestPoint;
    opt.branches_at_postcode_boundaries_only = o->branches_at_postcode_boundaries_only != 0;
    opt.keep_triangles = o->keep_triangles != 0;
    opt.split_in_place = o->force_sweep == 0;
    ppc::SkeletonResult r = ppc::skeletonize(m, opt);
    ppc::WkbWriter w(m.srid);
    ctx->skeleton.clear();
    if (o->no_rows) return;
    ctx->skeleton.reserve(r.segments.size() + r.triangles.size());
    for (const auto& s : r.segments)
      ctx->skeleton.push_back({m.faces[s.face].source_id, s.kind == 2 ? "branch" : "skeleton", s.triangle_type,
                               w.linestring({m.to_global(s.x0, s.y0), m.to_global(s.x1, s.y1)})});
    for (const auto& t : r.triangles) {
      ppc::Polygon p;
      for (int i = 0; i < 4; ++i) p.shell.push_back(m.to_global(t.x[i % 3], t.y[i % 3]));
      ctx->skeleton.push_back({m.faces[t.face].source_id, "triangle", t.type, w.polygon(p)});
    }
  });
}

int ppc_run_assign(ppc_ctx* ctx, int nearest) {
  return guarded(ctx, [&] { ppc::assign(ctx->model, false, nearest != 0); });
}

int ppc_set_infrastructure_mode(ppc_ctx* ctx, int mode) {
  return guarded(ctx, [&] {
    if (mode < 0 || mode > 2 || !ctx->model.parcels.empty())
      throw ppc::InputError("the infrastructure mode must be 0, 1 or 2, set before the parcels",
                            "This is an internal call; infrastructure => 'codes', 'shape' or 'both'.");
    ctx->model.infrastructure_mode = mode;
  });
}

int ppc_run_infrastructure_by_shape(ppc_ctx* ctx) {
  return guarded(ctx, [&] { ppc::infrastructure_by_shape(ctx->model); });
}

int ppc_add_building(ppc_ctx* ctx, const char* building_id, const uint8_t* wkb, size_t len, const char* rowref) {
  return guarded(ctx, [&] {
    ppc::add_footprint(ctx->model, building_id ? building_id : "", wkb, len, rowref ? rowref : "a row");
  });
}

int ppc_run_buildings(ppc_ctx* ctx) {
  return guarded(ctx, [&] { ppc::glue_buildings(ctx->model); });
}

int ppc_run_connect_parts(ppc_ctx* ctx) {
  return guarded(ctx, [&] { ppc::connect_parts(ctx->model); });
}

int ppc_run_assign_phase1(ppc_ctx* ctx) {
  return guarded(ctx, [&] { ppc::assign(ctx->model, true); });
}

int ppc_prepare_edges(ppc_ctx* ctx) {
  return guarded(ctx, [&] {
    ppc::Stopwatch sw;
    ctx->edges = ppc::edge_rows(ctx->model);
    ctx->model.stat("seconds_rows_edges", sw.seconds());
  });
}

int ppc_run_merge(ppc_ctx* ctx) {
  return guarded(ctx, [&] {
    ctx->merged = ppc::merge(ctx->model);
    region_rows(ctx);
    // The rows and regions are made: the arrangement is not needed any more.
    // Freeing it now keeps it out of the output's peak memory and out of the
    // free that follows a cancel during the output (0.3 s at 40,000 parcels).
    ctx->model.poll();
    ppc::Stopwatch sw_free;
    ctx->model.arr.clear();
    ctx->model.stat("seconds_free_arrangement", sw_free.seconds());
  });
}

size_t ppc_edge_count(const ppc_ctx* ctx) { return ctx->edges.size(); }

void ppc_edge_get(const ppc_ctx* ctx, size_t i, ppc_edge_row* out) {
  const ppc::EdgeRow& r = ctx->edges[i];
  out->left_face = r.left;
  out->right_face = r.right;
  out->kind = r.kind == ppc::EdgeKind::Split ? "split" : r.kind == ppc::EdgeKind::Boundary ? "boundary" : "skeleton";
  out->wkb = r.wkb.data();
  out->wkb_len = r.wkb.size();
}

size_t ppc_region_count(const ppc_ctx* ctx) { return ctx->merged.regions.size(); }

void ppc_region_get(const ppc_ctx* ctx, size_t i, ppc_region_row* out) {
  const ppc::Region& r = ctx->merged.regions[i];
  out->region_id = static_cast<int32_t>(i + 1);
  out->n_postcodes = static_cast<int32_t>(ctx->region_postcodes[i].size());
  out->postcodes = ctx->region_postcodes[i].data();
  out->n_faces = r.faces;
  out->n_addressed = r.addressed;
  out->n_assigned = r.assigned;
  out->n_parts = r.parts;
  out->q = r.q;
  out->area = r.area;
  out->wkb = ctx->region_wkb[i].data();
  out->wkb_len = ctx->region_wkb[i].size();
}

double ppc_map_q(const ppc_ctx* ctx) { return ctx->merged.map_q; }

size_t ppc_skeleton_count(const ppc_ctx* ctx) { return ctx->skeleton.size(); }

void ppc_skeleton_get(const ppc_ctx* ctx, size_t i, ppc_skeleton_row* out) {
  const auto& r = ctx->skeleton[i];
  out->source_face_id = r.source_id;
  out->kind = r.kind;
  out->triangle_type = r.type;
  out->wkb = r.wkb.data();
  out->wkb_len = r.wkb.size();
}

int ppc_prepare_faces(ppc_ctx* ctx) {
  return guarded(ctx, [&] {
    ppc::Stopwatch sw;
    ppc::assign_face_ids(ctx->model);
    if (!ctx->ids_frozen) ppc::freeze_source_ids(ctx->model);
    ctx->faces = ppc::face_rows(ctx->model);
    const auto& codes = ctx->model.codes;
    ctx->code_postcodes.assign(codes.size(), {});
    for (size_t k = 0; k < codes.size(); ++k)
      for (const std::string& s : codes[k]) ctx->code_postcodes[k].push_back(s.c_str());
    ctx->model.stat("seconds_rows_faces", sw.seconds());
  });
}

size_t ppc_face_count(const ppc_ctx* ctx) { return ctx->faces.size(); }

void ppc_face_get(const ppc_ctx* ctx, size_t i, ppc_face_row* out) { face_row_out(ctx, ctx->faces[i], out); }

int ppc_add_polygon(ppc_ctx* ctx, const uint8_t* wkb, size_t len, const char* rowref) {
  return guarded(ctx, [&] { ctx->polygons.add(wkb, len, rowref ? rowref : "?"); });
}

int ppc_run_polygon_edges(ppc_ctx* ctx, ppc_polygon_edges_summary* out) {
  return guarded(ctx, [&] {
    ppc::PolygonEdgesResult r = ctx->polygons.run();
    ppc::WkbWriter w(ctx->model.srid);
    std::vector<uint8_t> buf;
    ctx->polygon_edges = ppc::RowSet<ppc::WkbRef>();
    for (const ppc::LineString& l : r.edges) {
      buf.clear();
      w.linestring(l, buf);
      ctx->polygon_edges.rows.push_back(ctx->polygon_edges.store.add(buf));
    }
    *out = ppc_polygon_edges_summary{r.polygons, r.rings,   r.segments, r.duplicates, r.crossings, r.faces,
                                     r.gaps,     r.overlaps, r.inconsistent, r.gap_area, r.overlap_area};
  });
}

size_t ppc_polygon_edge_count(const ppc_ctx* ctx) { return ctx->polygon_edges.size(); }

void ppc_polygon_edge_get(const ppc_ctx* ctx, size_t i, const uint8_t** wkb, size_t* len) {
  const ppc::WkbRef& r = ctx->polygon_edges[i];
  *wkb = r.data();
  *len = r.size();
}

size_t ppc_anomaly_count(const ppc_ctx* ctx) { return ctx->model.anomalies.size(); }

void ppc_anomaly_get(const ppc_ctx* ctx, size_t i, ppc_anomaly_row* out) {
  const ppc::Anomaly& a = ctx->model.anomalies[i];
  out->kind = a.kind.c_str();
  out->parcel_id = a.parcel_id.empty() ? nullptr : a.parcel_id.c_str();
  // Anomalies name M1 faces: their M1 ids once M2 has renumbered the faces.
  const auto& faces = ctx->model.faces;
  out->face_id = a.face >= 0 && static_cast<size_t>(a.face) < faces.size()
                     ? (ctx->ids_frozen ? faces[a.face].source_id : faces[a.face].id)
                     : 0;
  out->detail = a.detail.c_str();
  out->wkb = a.wkb.empty() ? nullptr : a.wkb.data();
  out->wkb_len = a.wkb.size();
}

size_t ppc_stat_count(const ppc_ctx* ctx) { return ctx->model.stats.size(); }

void ppc_stat_get(const ppc_ctx* ctx, size_t i, const char** name, double* value) {
  *name = ctx->model.stats[i].first.c_str();
  *value = ctx->model.stats[i].second;
}

// ---- batch reverse geocoding ----

int ppc_locator_add_region(ppc_ctx* ctx, int32_t region_id, const uint8_t* wkb, size_t len, const char* rowref) {
  return guarded(ctx, [&] {
    const std::string where = std::string("region ") + (rowref ? rowref : "?");
    ppc::WkbGeometry g;
    try {
      g = ppc::read_wkb(wkb, len);
    } catch (const ppc::InputError& e) {
      throw ppc::InputError(where + ": " + e.what());
    }
    if (g.type != static_cast<uint32_t>(ppc::WkbType::Polygon) &&
        g.type != static_cast<uint32_t>(ppc::WkbType::MultiPolygon))
      throw ppc::InputError(where + " is a " + ppc::wkb_type_name(g.type) + ", not a POLYGON or MULTIPOLYGON");
    if (region_id <= 0) throw ppc::InputError(where + " has region_id " + std::to_string(region_id) + ", not > 0");
    ctx->locator.add_region(region_id, g.polygons);
  });
}

int ppc_locator_build(ppc_ctx* ctx) {
  return guarded(ctx, [&] {
    // The index's budget: half the context's memory ceiling, so that the
    // edges already read (about as large) and the rest of the call fit
    // under it too, and at most the default, which holds a full 2049 x 2049
    // grid with items for a few million ordinary edges (past that the grid
    // just gets coarser). The budget is checked before the index is
    // allocated; poll() sees the ceiling only after the fact.
    const int64_t limit = ctx->model.memory_limit();
    const uint64_t budget = limit > 0 ? std::min<uint64_t>(static_cast<uint64_t>(limit) / 2, ppc::RegionLocator::kDefaultBudget)
                                      : ppc::RegionLocator::kDefaultBudget;
    ctx->locator.build([ctx] { ctx->model.poll(); }, std::max<uint64_t>(budget, 1));
  });
}

int32_t ppc_locator_find(ppc_ctx* ctx, double x, double y) {
  try {
    return ctx->locator.locate(x, y);
  } catch (...) {
    return -1;
  }
}

void ppc_locator_stats(const ppc_ctx* ctx, size_t* edges, size_t* cells, size_t* uniform_cells, size_t* bytes) {
  *edges = ctx->locator.edges();
  *cells = ctx->locator.cells();
  *uniform_cells = ctx->locator.uniform_cells();
  *bytes = ctx->locator.memory_bytes();
}

}  // extern "C"
