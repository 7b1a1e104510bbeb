// The order of the paper's steps, in one place: every caller (the SQL
// functions in src/pg, the fuzzers, the tests) runs a build as a sequence
// of ppc_pipeline_step() calls, and only this table says which steps a
// target needs and which options imply others.
#include "ppc_core.h"

namespace {

struct Step {
  const char* name;
  ppc_target from;  // the first target that needs the step
  bool (*wanted)(const ppc_pipeline&);
  int (*run)(ppc_ctx*, const ppc_pipeline&);
};

bool always(const ppc_pipeline&) { return true; }

const Step kSteps[] = {
    // (the Voronoi baseline's faces take their nearest site: no point location)
    {"M1 load", PPC_UNTIL_FACES, always,
     [](ppc_ctx* c, const ppc_pipeline& p) { return ppc_run_load_located(c, !p.voronoi); }},
    // the Voronoi baseline: every piece of a cell takes its site's postcodes
    {"Voronoi cells", PPC_UNTIL_FACES, [](const ppc_pipeline& p) { return p.voronoi != 0; },
     [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_voronoi_cells(c); }},
    // faces without address that are long and narrow, as roads (issue 20)
    {"infrastructure by shape", PPC_UNTIL_FACES, [](const ppc_pipeline& p) { return p.infrastructure_by_shape != 0; },
     [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_infrastructure_by_shape(c); }},
    // recommendation 3: a face with k postcodes becomes k faces, before M2
    {"split multi-postcode faces", PPC_UNTIL_ASSIGN, [](const ppc_pipeline& p) { return p.split_multi != 0; },
     [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_split_multi(c); }},
    // recommendation 1 (two-phase merge): assign up to the infrastructure first
    {"M3 assign, phase 1", PPC_UNTIL_ASSIGN, [](const ppc_pipeline& p) { return p.two_phase != 0; },
     [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_assign_phase1(c); }},
    {"M2 skeletonize", PPC_UNTIL_SKELETON, [](const ppc_pipeline& p) { return p.skeletonize != 0; },
     [](ppc_ctx* c, const ppc_pipeline& p) {
       ppc_skeleton_options o = p.skeleton;
       // after phase 1, branch only where the merged areas' postcodes differ
       if (p.two_phase && p.until >= PPC_UNTIL_ASSIGN) o.branches_at_postcode_boundaries_only = 1;
       // a build that goes on to the map has the split faces: no skeleton rows
       if (p.until >= PPC_UNTIL_ASSIGN || p.partition) o.no_rows = 1, o.keep_triangles = 0;
       return ppc_run_skeletonize(c, &o);
     }},
    // a partition of a partitioned build: its faces instead of M3 and M4
    {"partition faces", PPC_UNTIL_SKELETON, [](const ppc_pipeline& p) { return p.partition != 0; },
     [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_partition(c); }},
    // recommendation 5: faces a building footprint reaches into, held together
    {"buildings", PPC_UNTIL_ASSIGN, [](const ppc_pipeline& p) { return p.buildings != 0; },
     [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_buildings(c); }},
    {"M3 assign", PPC_UNTIL_ASSIGN, always, [](ppc_ctx* c, const ppc_pipeline& p) { return ppc_run_assign(c, !p.unreachable_null); }},
    // connected regions (paper section 5.2, recommendation 2), an option
    {"connect parts", PPC_UNTIL_ASSIGN, [](const ppc_pipeline& p) { return p.connect_parts != 0; },
     [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_connect_parts(c); }},
    {"face rows", PPC_UNTIL_FACES, always, [](ppc_ctx* c, const ppc_pipeline&) { return ppc_prepare_faces(c); }},
    {"edge rows", PPC_UNTIL_MAP, always, [](ppc_ctx* c, const ppc_pipeline&) { return ppc_prepare_edges(c); }},
    {"M4 merge", PPC_UNTIL_MAP, always, [](ppc_ctx* c, const ppc_pipeline&) { return ppc_run_merge(c); }},
};
constexpr int kNumSteps = static_cast<int>(sizeof kSteps / sizeof kSteps[0]);

bool needed(const Step& s, const ppc_pipeline& p) { return p.until >= s.from && s.wanted(p); }

}  // namespace

extern "C" {

void ppc_pipeline_init(ppc_pipeline* p, ppc_target until) {
  *p = ppc_pipeline{};
  p->until = until;
  p->skeletonize = until >= PPC_UNTIL_SKELETON;
  p->skeleton.steiner_spacing = 25;
  p->skeleton.junctions = PPC_JUNCTIONS_JONES;
  p->skeleton.branches = PPC_BRANCHES_CLOSEST;
  p->next = 0;
}

int ppc_pipeline_step(ppc_ctx* ctx, ppc_pipeline* p, int* more, const char** step) {
  *more = 0;
  *step = nullptr;
  if (p->until < PPC_UNTIL_SKELETON) p->skeletonize = 0;
  if (p->until < PPC_UNTIL_ASSIGN) p->two_phase = p->split_multi = 0;
  while (p->next < kNumSteps && !needed(kSteps[p->next], *p)) ++p->next;
  if (p->next >= kNumSteps) return PPC_OK;
  const Step& s = kSteps[p->next++];
  *step = s.name;
  int rc = s.run(ctx, *p);
  if (rc != PPC_OK) return rc;
  while (p->next < kNumSteps && !needed(kSteps[p->next], *p)) ++p->next;
  *more = p->next < kNumSteps;
  return PPC_OK;
}

}  // extern "C"
