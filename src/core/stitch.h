// ppc core: the stitch of a partitioned build (docs/partitioned.md). The
// partitions wrote their faces (the serial build's faces, with ids, M1 ids,
// parcels, postcodes) and each face's boundary as halfedge walks; the
// stitch matches the halfedges of neighbouring faces into one face map,
// whichever partitions built them, and runs M3 and M4 on it with the
// serial build's code (assign.h, merge.h), so that the map is the serial
// map. It holds the faces' boundaries and their graph, no arrangement.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "assign.h"
#include "merge.h"
#include "model.h"
#include "output.h"

namespace ppc {

// Every halfedge of the stitched faces: face f's halfedges are
// [first[f], first[f + 1]), each boundary cycle in the order of its walk
// (the face on the left). twin: the matching halfedge of the face across,
// kNone where nothing is across (the outside). Local coordinates of the
// whole input's origin. Also M4's face map (merge.h's Topo).
struct HalfedgeTable {
  using H = uint32_t;
  static constexpr uint32_t kNone = UINT32_MAX;
  std::vector<XY> src;
  std::vector<int32_t> face_of;
  std::vector<uint32_t> nxt, tw;
  std::vector<uint32_t> first{0};
  std::vector<uint8_t> kind;  // EdgeKind of each halfedge (the same as its twin's)
  std::vector<uint8_t> marks;
  size_t edges = 0;

  template <class F>
  void each_edge(F&& f) const {
    for (uint32_t h = 0; h < src.size(); ++h)
      if (tw[h] == kNone || h < tw[h]) f(h);
  }
  template <class F>
  void each_halfedge(F&& f) const {
    for (uint32_t h = 0; h < src.size(); ++h) f(h);
  }
  int32_t face(H h) const { return h == kNone ? -1 : face_of[h]; }
  H twin(H h) const { return tw[h]; }
  H next(H h) const { return nxt[h]; }
  XY source(H h) const { return src[h]; }
  size_t number_of_edges() const { return edges; }
  void unmark(H e) {
    marks[e] = 0;
    if (tw[e] != kNone) marks[tw[e]] = 0;
  }
  void mark(H h) { marks[h] = 1; }
  bool marked(H h) const { return marks[h] != 0; }
};

// Appends face f's boundary as the partitions write it for the stitch:
// per boundary cycle (as CGAL keeps it, the face on the left) its number
// of vertices k, then k triples (x, y, kind): a vertex in local grid units
// and the EdgeKind of the halfedge from it to the next vertex.
void append_walk(Arrangement::Face_const_handle f, std::vector<double>& out);

class Stitch {
 public:
  explicit Stitch(Model& m) : m_(m) {}
  // The faces in id order (1, 2, ...). walk: as append_walk writes it.
  // Refuses (InputError) ids out of order, walks that are not well formed,
  // and more halfedges than the table can index.
  void add_face(int32_t id, int32_t source_id, const std::string& parcel_id, std::vector<std::string> postcodes,
                bool infrastructure, const double* walk, size_t n_walk);
  size_t faces() const { return m_.faces.size(); }
  // Matches the halfedges (refusing a halfedge that two faces have: the
  // faces overlap, or whose twin has another kind), then M3 and M4.
  MergeResult run(bool nearest);
  // After run: the map's edge rows, as edge_rows gives the serial map's
  // (output.h), from the matched halfedges.
  EdgeRows edge_rows() const;

 private:
  void match();
  Model& m_;
  HalfedgeTable t_;
};

}  // namespace ppc
