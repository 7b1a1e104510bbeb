// ppc_gentown -- deterministic generator of synthetic Dutch-style cadastral
// towns for ppc tests and benchmarks (see README.md in this directory).
//
//   ppc_gentown --parcels N [--seed S=1] [--srid 28992] [--origin-x 155000]
//               [--origin-y 463000] [--prefix town] [--schema public]
//               [--messy] [--extent] [--selfcheck]
//
// Writes a psql script to stdout that (re)creates <prefix>_edges,
// <prefix>_parcels, <prefix>_buildings, <prefix>_centrelines, <prefix>_truth
// and <prefix>_meta (--messy / --extent: also <prefix>_extent and
// <prefix>_features, and --messy leaves land without parcels: a river with an
// island, gaps, slivers, a margin up to the extent).  Same arguments give byte-identical output (own PRNG,
// no <random> distributions).  C++17, standard library only.
//
// How it works: the town is laid out in a local frame (metres, axis-aligned
// bands of blocks separated by straight east-west streets, north-south streets
// per band), then rotated and moved to the origin on output.  Every boundary
// is a Line between two vertex ids; any vertex lying on a Line is registered
// on it, so the boundary graph is noded by construction.  Parcels are rings of
// pieces of Lines.  The edges table is made by chaining the graph's segments
// between topological nodes (degree != 2, plus the outer corners).

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

namespace {

const char* const kVersion = "ppc_gentown 1.0";
const double kPi = 3.14159265358979323846;

[[noreturn]] void die(const char* what) {
  std::fprintf(stderr, "ppc_gentown: internal error: %s\n", what);
  std::exit(3);
}

// ------------------------------------------------------------------ PRNG
uint64_t splitmix64(uint64_t& x) {
  uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}
uint64_t mix(uint64_t a, uint64_t b, uint64_t c = 0) {
  uint64_t x = a ^ 0x243F6A8885A308D3ULL;
  uint64_t h = splitmix64(x);
  x = h ^ (b * 0x9E3779B97F4A7C15ULL);
  h = splitmix64(x);
  x = h ^ (c * 0xC2B2AE3D27D4EB4FULL);
  return splitmix64(x);
}
struct Rng {  // xoshiro256**
  uint64_t s[4];
  explicit Rng(uint64_t seed) {
    uint64_t x = seed;
    for (auto& v : s) v = splitmix64(x);
  }
  static uint64_t rotl(uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  uint64_t next() {
    const uint64_t r = rotl(s[1] * 5, 7) * 9;
    const uint64_t t = s[1] << 17;
    s[2] ^= s[0];
    s[3] ^= s[1];
    s[1] ^= s[2];
    s[0] ^= s[3];
    s[2] ^= t;
    s[3] = rotl(s[3], 45);
    return r;
  }
  double u01() { return static_cast<double>(next() >> 11) * (1.0 / 9007199254740992.0); }
  double uni(double a, double b) { return a + (b - a) * u01(); }
  int range(int a, int b) {  // inclusive
    if (b <= a) return a;
    return a + static_cast<int>(next() % static_cast<uint64_t>(b - a + 1));
  }
  bool chance(double p) { return u01() < p; }
};

// ------------------------------------------------------------ geometry
struct P2 {
  double x, y;
};
inline double dist(P2 a, P2 b) { return std::hypot(a.x - b.x, a.y - b.y); }

struct Box {
  double x0, y0, x1, y1;
};

// A straight (arc < 0) or circular (arc >= 0) piece of boundary between
// vertices a and b.  Vertices lying on a straight Line are kept in mid,
// sorted by their distance t from a.  graph == false: helper lines (street
// centrelines used for the truth polygons), not part of the boundary graph.
struct Line {
  int a, b, arc;
  bool graph;
  std::vector<std::pair<double, int>> mid;
};
struct ArcG {
  double cx, cy, r, mx, my;  // centre, radius, a point halfway along the arc
};
struct Piece {  // the part of a Line from vertex `from` to vertex `to`
  int line, from, to;
};

struct PSeg {
  int line, v0, v1;
  double len;
};
struct Path {  // a chain of Lines; cyclic paths are walked forward only
  std::vector<PSeg> s;
  std::vector<double> cum;
  double total = 0;
  bool cyclic = false;
};

enum : uint8_t { C_BUILT = 11, C_ROAD = 41, C_PARK = 55, C_GARDEN = 57, C_FIELD = 63, C_WATER = 89 };

struct Parcel {
  double px = 0, py = 0;  // location point (local frame)
  int ringOff = -1, ringLen = 0;
  int pcOff = -1;
  uint8_t pcN = 0;
  uint8_t culture = 0;
  uint8_t apt = 0;  // apartment block: number of postcodes wanted
  int block = -1;
  int bldg = -1;
  int section = 0, number = 0;
};
struct Bldg {
  double x0, y0, x1, y1;
  int parcel;
};
struct Front {  // a parcel fronting a street side
  uint64_t key;  // street * 2 + (side == 'R')
  double ord;    // position along the street
  int parcel;
  int sideLine, fa, fb;  // frontage on the block side line (in street direction)
  int clLine;            // centreline helper line
  bool hAxis;            // street runs along x
  int district;
};
struct TruthSeq {
  int code, street;
  char side;
  int pOff, pLen;  // parcels in truthParcels
  int sideLine, fa, fb, clLine, ca, cb;
  bool hAxis;
};
struct StreetSeg {
  double x0, y0, x1, y1, w;
  int name;
};
struct Entry {
  double lo, hi;
  int line;
};
enum : int { RN_JUNC = 0, RN_BRIDGE = 1, RN_TERM = 2 };
enum : int { RS_H = 0, RS_V = 1, RS_BRS = 2, RS_BRN = 3, RS_TH = 4, RS_TV = 5 };
struct RNode {
  double x, y;
  int kind;
  int cluster = -1;
};
struct RSeg {
  int n0, n1, kind;
  int lineA = -1, lineB = -1;  // side lines (H: south/north, V: west/east)
  int axis = 0;                // 0: cut at x (across an E-W road), 1: cut at y
  double flo = 0, fhi = 0;     // feasible cut interval
  bool feasible = false;
  int street = -1;
  int va = -1, vb = -1;  // bridge cuts: fixed end vertices
  bool cut = false;
  double cutPos = 0;
};

// --------------------------------------------------------------- output
struct Out {
  FILE* f;
  std::vector<char> buf;
  size_t n = 0;
  explicit Out(FILE* ff) : f(ff), buf(1 << 20) {}
  ~Out() { flush(); }
  void flush() {
    if (n && std::fwrite(buf.data(), 1, n, f) != n) {
      std::fprintf(stderr, "ppc_gentown: write error\n");
      std::exit(1);
    }
    n = 0;
  }
  void put(char c) {
    if (n == buf.size()) flush();
    buf[n++] = c;
  }
  void str(const char* s, size_t len) {
    if (n + len > buf.size()) flush();
    if (len > buf.size()) {
      if (std::fwrite(s, 1, len, f) != len) std::exit(1);
      return;
    }
    std::memcpy(buf.data() + n, s, len);
    n += len;
  }
  void str(const char* s) { str(s, std::strlen(s)); }
  void str(const std::string& s) { str(s.data(), s.size()); }
  void i64(int64_t v) {
    char t[24];
    int k = 0;
    bool neg = v < 0;
    uint64_t u = neg ? static_cast<uint64_t>(-(v + 1)) + 1 : static_cast<uint64_t>(v);
    do {
      t[k++] = static_cast<char>('0' + u % 10);
      u /= 10;
    } while (u);
    if (neg) put('-');
    while (k) put(t[--k]);
  }
  void mm(int64_t v) {  // millimetres as metres with 3 decimals
    if (v < 0) {
      put('-');
      v = -v;
    }
    i64(v / 1000);
    put('.');
    int r = static_cast<int>(v % 1000);
    put(static_cast<char>('0' + r / 100));
    put(static_cast<char>('0' + (r / 10) % 10));
    put(static_cast<char>('0' + r % 10));
  }
  void xy(int64_t x, int64_t y) {
    mm(x);
    put(' ');
    mm(y);
  }
};

// ----------------------------------------------------------------- names
const char* const kStems[] = {
    "Eiken", "Beuken", "Linden", "Iepen", "Berken", "Wilgen", "Populieren", "Kastanje", "Esdoorn",
    "Elzen", "Hazelaar", "Meidoorn", "Vlier", "Hulst", "Taxus", "Ceder", "Dennen", "Sparren", "Platanen",
    "Walnoot", "Kersen", "Appel", "Peren", "Pruimen", "Rozen", "Tulpen", "Narcissen", "Krokus", "Lelie",
    "Iris", "Dahlia", "Anjer", "Viooltjes", "Zonnebloem", "Klaver", "Hyacinten", "Jasmijn", "Lavendel",
    "Margriet", "Distel", "Heide", "Brem", "Boterbloem", "Korenbloem", "Merel", "Lijster", "Spreeuwen",
    "Vinken", "Mezen", "Kievit", "Reiger", "Zwaluw", "Ooievaar", "Valken", "Buizerd", "Uilen", "Specht",
    "Wielewaal", "Roodborst", "Leeuwerik", "Kwartel", "Fazant", "Grutto", "Tureluur", "Rembrandt",
    "Vermeer", "Frans Hals", "Jan Steen", "Mondriaan", "Van Gogh", "Escher", "Breitner", "Israels",
    "Mesdag", "Erasmus", "Spinoza", "Huygens", "Grotius", "Thorbecke", "De Ruyter", "Tromp", "Piet Hein",
    "Oldenbarnevelt", "Wilhelmina", "Juliana", "Beatrix", "Emma", "Oranje", "Nassau", "Molen", "Kerk",
    "School", "Dorps", "Haven", "Sluis", "Dijk", "Polder", "Markt", "Brink", "Stations", "Burg", "Slot",
    "Hoeve", "Akker", "Weide", "Veld", "Beemd", "Kamp", "Bleek", "Vaart", "Ambacht", "Gilde", "Smids",
    "Bakkers", "Kuipers", "Schippers", "Vissers", "Boeren", "Zuivel", "Kaas", "Graan", "Hooi", "Vlas"};
const char* const kStreetSuffix[] = {"straat", "laan", "weg", "hof", "dreef", "pad", "singel", "erf", "plein", "gaarde"};
const char* const kNamePrefix[] = {"Nieuwe ", "Oude ", "Korte ", "Lange ", "Kleine ", "Grote ", "Hoge ", "Lage "};

struct NameGen {
  std::vector<std::string> names;
  std::map<std::string, int> used;
  Rng r;
  explicit NameGen(uint64_t seed) : r(seed) {}
  int add(const std::string& s) {
    used[s] = 1;
    names.push_back(s);
    return static_cast<int>(names.size()) - 1;
  }
  // kind 0: residential street, 1: main road, 2: quay, 3: canal, 4: river (--messy)
  int make(int kind) {
    const int ns = static_cast<int>(sizeof(kStems) / sizeof(kStems[0]));
    for (int attempt = 0; attempt < 400; ++attempt) {
      std::string s;
      if (attempt >= 40) s = kNamePrefix[r.range(0, 7)];
      s += kStems[r.range(0, ns - 1)];
      switch (kind) {
        case 1: s += "weg"; break;
        case 2: s += "kade"; break;
        case 3: s += (r.chance(0.7) ? "gracht" : "vaart"); break;
        case 4: s += (r.chance(0.5) ? "vliet" : "stroom"); break;
        default: s += kStreetSuffix[r.range(0, 9)]; break;
      }
      if (kind == 3) s += " (canal)";
      if (kind == 4) s += " (river)";
      if (!used.count(s)) return add(s);
    }
    for (int k = 2;; ++k) {
      std::string s = std::string(kStems[r.range(0, ns - 1)]) + kStreetSuffix[r.range(0, 9)] + " " +
                      std::to_string(k);
      if (!used.count(s)) return add(s);
    }
  }
};

// ---------------------------------------------------------------- layout
struct VSt {
  double xb, xt, w;  // centreline x at the lower / upper junction, width
  int through;       // through street index, -1 for a street of this band only
  bool main;
  int name;
  int nodeBot = -1, nodeTop = -1, clLine = -1, street = -1;
};
struct BandL {
  double y0 = 0, y1 = 0, ycb = 0, yct = 0;
  std::vector<VSt> st;
  int firstBlock = 0;
};
struct GapL {
  bool main = false, canal = false;
  double w = 0, ylo = 0, yhi = 0, q1 = 0, q2 = 0, wq1 = 0, wq2 = 0, wc = 0;
  int stripS = -1, stripN = -1;
  int name = -1, name2 = -1, canalName = -1;
  int beltSL = -1, beltNL = -1, beltSR = -1, beltNR = -1;  // main road / canal lines in the belts
  std::vector<double> bL, bR;                               // canal: bridge sides per through street
  std::vector<Entry> canalS, canalN;                        // canal: town water edges
  std::vector<int> brS, brN;                                // canal: bridge segments (road graph)
  std::vector<int> brLl, brLr;                              // canal: west / east side line of each bridge
  std::vector<int> brNode;                                  // canal: bridge node of each through street
};
struct ThroughL {
  std::vector<double> x;  // centreline x at each gap
  double w = 10;
  bool main = false;
  int name = -1;
  int tvWb = -1, tvEb = -1, tvWt = -1, tvEt = -1;  // main road sides in the bottom/top belt
};
struct BlockL {
  int band = 0, k = 0;
  double y0 = 0, y1 = 0, xl0 = 0, xl1 = 0, xr0 = 0, xr1 = 0;
  double r[4] = {0, 0, 0, 0};  // corner radii: 0 BL, 1 BR, 2 TR, 3 TL
  bool park = false;
  int district = 0;
  int Lb = -1, Lr = -1, Lt = -1, Ll = -1;
  int A[4] = {-1, -1, -1, -1};
  int Pb0 = -1, Pb1 = -1, Pr0 = -1, Pr1 = -1, Pt0 = -1, Pt1 = -1, Pl0 = -1, Pl1 = -1;
  Box arcBox[4];
  double xl(double y) const { return xl0 + (xl1 - xl0) * (y - y0) / (y1 - y0); }
  double xr(double y) const { return xr0 + (xr1 - xr0) * (y - y0) / (y1 - y0); }
};
struct Strip {
  double ylo = 0, yhi = 0, yc = 0, xs = 0, xe = 0, w = 0;
  int gap = 0;
  bool main = false;
  int name = -1;
  std::vector<Entry> S, N;
  std::vector<double> jx;
  std::vector<int> jn;
  std::vector<int> segAfter;  // street segment id between junction i and i+1
  int clLine = -1;
};
struct Style {
  double fmin, fmax, sfmin, sfmax, bdmin, bdmax, gapmin, gapmax, pGarden;
};
const Style kStyles[3] = {
    {5.0, 7.0, 0.7, 2.5, 8.0, 11.0, 0.0, 0.0, 0.15},   // terraced houses
    {7.0, 10.0, 2.0, 5.0, 9.0, 12.0, 0.5, 2.0, 0.10},  // semi-detached
    {9.0, 12.0, 3.0, 6.5, 9.0, 13.0, 1.5, 3.5, 0.06},  // detached
};

// letter pairs of Dutch postcodes: no F I O Q U Y, and no SA SD SS
std::vector<std::string> makeLetterPairs() {
  const char* al = "ABCDEGHJKLMNPRSTVWXZ";
  std::vector<std::string> v;
  for (int i = 0; al[i]; ++i)
    for (int j = 0; al[j]; ++j) {
      if (al[i] == 'S' && (al[j] == 'A' || al[j] == 'D' || al[j] == 'S')) continue;
      v.push_back(std::string(1, al[i]) + al[j]);
    }
  return v;
}
const int kPairs = 397;

// ------------------------------------------------------------------ town
struct Town {
  // ---- inputs
  uint64_t seed = 1;
  int targetN = 0;
  bool small = false;
  int nb = 2, nInt = 1;
  double bpi = 2.0;  // blocks per through interval
  double f = 1.0;    // frontage scale
  // ---- model
  std::vector<P2> vx;
  std::vector<int> vHost;
  std::vector<double> vT;
  std::vector<char> forced;
  std::vector<Line> lines;
  std::vector<ArcG> arcs;
  std::vector<Parcel> parcels;
  std::vector<Piece> ringPool;
  std::vector<Bldg> bldgs;
  std::vector<Front> fronts;
  std::vector<int> pcPool;
  std::vector<TruthSeq> truth;
  std::vector<int> truthParcels;
  std::vector<StreetSeg> streets;
  std::vector<RNode> rnodes;
  std::vector<RSeg> rsegs;
  NameGen names{1};
  // ---- layout
  double X0 = 0, X1 = 0, W = 0, Y0 = 0, Y1 = 0, H = 0;
  double Lmin = 60, Lmax = 200, Lmean = 130;
  std::vector<GapL> gaps;
  std::vector<BandL> bands;
  std::vector<ThroughL> thr;
  std::vector<BlockL> blocks;
  std::vector<Strip> strips;
  std::map<std::pair<double, double>, int> evMap;
  int Lob = -1, Lor = -1, Lot = -1, Lol = -1;
  std::vector<Entry> urbL, urbR, urbB, urbT, beltLE, beltRE;
  // ---- districts / postcodes
  int ndx = 1, ndy = 1, secNX = 1, secNY = 1;
  std::vector<int> distStyle, distNum, distCount;
  int nextSpare = 0;
  int canalStreets = 0;
  int anomalies = 0;
  int failedBldg = 0;
  int nRoadParcels = 0;
  // ---- --messy / --extent (unparcelled land; see README.md).  Both off by
  // default, and then nothing below changes the town or the output.
  bool messy = false, wantExtent = false;
  int riverGap = -1;     // the canal gap that is a river without parcels
  int riverStreets = 0;  // its centrelines
  int cor[4] = {-1, -1, -1, -1};  // outer corners: (0,0) (W,0) (W,H) (0,H)
  struct GapCand {  // room for a gap/sliver: bulge from a division line towards -x
    int line;
    double ya, yb, dmax;
  };
  std::vector<GapCand> gapCands;
  struct RItem {  // one item of a feature ring: a piece of a Line (line >= 0, `to` included) or a point
    int line, from, to;
    P2 p;
  };
  using Ring = std::vector<RItem>;
  enum : int { F_RIVER = 0, F_GAP = 1, F_SLIVER = 2, F_MARGIN = 3, F_ISLAND = 4 };
  struct Feat {
    int kind;
    std::vector<std::vector<Ring>> polys;  // polygons, each an outer ring and holes
  };
  std::vector<Feat> feats;
  std::vector<P2> ext;                            // the extent (counter-clockwise), local frame
  int iL1 = -1, iL2 = -1, iR1 = -1, iR2 = -1;     // its vertices at the river banks (west q1/q2, east q1/q2)
  std::vector<std::pair<int, int>> skipSeg;       // graph segments left out of the edges (river mouths)
  int nGaps = 0, nSlivers = 0, islandParcels = 0, unparcelledFaces = 0;
  double riverW = 0, islandArea = 0;

  // ================================================== model primitives
  int newV(double x, double y) {
    vx.push_back({x, y});
    vHost.push_back(-1);
    vT.push_back(0);
    forced.push_back(0);
    return static_cast<int>(vx.size()) - 1;
  }
  int newLine(int a, int b, bool graph = true) {
    if (a == b) die("degenerate line");
    lines.push_back(Line{a, b, -1, graph, {}});
    return static_cast<int>(lines.size()) - 1;
  }
  int newArcLine(int a, int b, const ArcG& g) {
    arcs.push_back(g);
    lines.push_back(Line{a, b, static_cast<int>(arcs.size()) - 1, true, {}});
    return static_cast<int>(lines.size()) - 1;
  }
  double lineLen(int L) const { return dist(vx[lines[L].a], vx[lines[L].b]); }
  // vertex at distance t from a on straight line L (deduplicated)
  int onLineT(int L, double t) {
    Line& ln = lines[L];
    if (ln.arc >= 0) die("vertex on arc");
    const P2 A = vx[ln.a], B = vx[ln.b];
    const double len = dist(A, B);
    const double tol = ln.graph ? 1e-6 : 0.02;
    if (t <= tol) return ln.a;
    if (t >= len - tol) return ln.b;
    auto it = std::lower_bound(ln.mid.begin(), ln.mid.end(), std::make_pair(t - tol, INT_MIN));
    if (it != ln.mid.end() && it->first <= t + tol) return it->second;
    if (ln.graph && (t < 0.05 || t > len - 0.05)) die("vertex too close to line end");
    const double u = t / len;
    const int v = newV(A.x + (B.x - A.x) * u, A.y + (B.y - A.y) * u);
    Line& ln2 = lines[L];
    it = std::lower_bound(ln2.mid.begin(), ln2.mid.end(), std::make_pair(t, INT_MIN));
    ln2.mid.insert(it, std::make_pair(t, v));
    vHost[v] = L;
    vT[v] = t;
    return v;
  }
  double tOfX(int L, double x) const {
    const P2 A = vx[lines[L].a], B = vx[lines[L].b];
    return (x - A.x) / (B.x - A.x) * dist(A, B);
  }
  double tOfY(int L, double y) const {
    const P2 A = vx[lines[L].a], B = vx[lines[L].b];
    return (y - A.y) / (B.y - A.y) * dist(A, B);
  }
  int onLineX(int L, double x) { return onLineT(L, tOfX(L, x)); }
  int onLineY(int L, double y) { return onLineT(L, tOfY(L, y)); }
  bool freeAt(int L, double t, double clr) const {
    const Line& ln = lines[L];
    const double len = lineLen(L);
    if (t < clr || t > len - clr) return false;
    auto it = std::lower_bound(ln.mid.begin(), ln.mid.end(), std::make_pair(t - clr, INT_MIN));
    return !(it != ln.mid.end() && it->first < t + clr);
  }
  // event vertex (shared by exact coordinates); host: line it lies on
  int ev(double x, double y, int host = -1, bool hostAlongX = true) {
    auto key = std::make_pair(x, y);
    auto it = evMap.find(key);
    if (it != evMap.end()) return it->second;
    int v = host >= 0 ? (hostAlongX ? onLineX(host, x) : onLineY(host, y)) : newV(x, y);
    evMap[key] = v;
    return v;
  }

  // ================================================== paths and rings
  void pathAdd(Path& p, int line, int v0, int v1) const {
    double len = dist(vx[v0], vx[v1]);
    if (len < 1e-6) len = 1e-6;
    p.cum.push_back(p.total);
    p.s.push_back(PSeg{line, v0, v1, len});
    p.total += len;
  }
  double posIn(const Path& p, int v) const {
    const int h = vHost[v];
    for (size_t i = 0; i < p.s.size(); ++i) {
      const PSeg& s = p.s[i];
      if (s.v0 == v) return p.cum[i];
      if (h >= 0 && s.line == h) {
        const bool fwd = lines[h].a == s.v0;
        return p.cum[i] + (fwd ? vT[v] : s.len - vT[v]);
      }
    }
    for (size_t i = 0; i < p.s.size(); ++i)
      if (p.s[i].v1 == v) return p.cum[i] + p.s[i].len;
    die("vertex not on path");
  }
  // append the pieces of path p from vertex u to vertex w
  void mv(std::vector<Piece>& r, const Path& p, int u, int w) const {
    if (u == w) return;
    const double eps = 1e-7;
    double su = posIn(p, u), sw = posIn(p, w);
    const size_t n = p.s.size();
    if (p.cyclic || sw > su) {
      if (p.cyclic && sw <= su + eps) sw += p.total;
      for (size_t k = 0; k < 2 * n; ++k) {
        const size_t i = k % n;
        const double lo = p.cum[i] + (k >= n ? p.total : 0.0), hi = lo + p.s[i].len;
        if (lo >= sw - eps) break;
        const double a = std::max(lo, su), b = std::min(hi, sw);
        if (b - a <= eps) continue;
        const int from = (su > lo + eps) ? u : p.s[i].v0;
        const int to = (sw < hi - eps) ? w : p.s[i].v1;
        r.push_back(Piece{p.s[i].line, from, to});
      }
    } else {
      for (size_t i = n; i-- > 0;) {
        const double lo = p.cum[i], hi = lo + p.s[i].len;
        const double a = std::min(hi, su), b = std::max(lo, sw);
        if (a - b <= eps) continue;
        const int from = (su < hi - eps) ? u : p.s[i].v1;
        const int to = (sw > lo + eps) ? w : p.s[i].v0;
        r.push_back(Piece{p.s[i].line, from, to});
      }
    }
  }
  Path linePath(int L) const {
    Path p;
    pathAdd(p, L, lines[L].a, lines[L].b);
    return p;
  }
  int idxOn(int L, int v) const {
    const Line& ln = lines[L];
    if (v == ln.a) return 0;
    if (v == ln.b) return static_cast<int>(ln.mid.size()) + 1;
    if (vHost[v] != L) die("piece vertex not on its line");
    auto it = std::lower_bound(ln.mid.begin(), ln.mid.end(), std::make_pair(vT[v], INT_MIN));
    if (it == ln.mid.end() || it->second != v) die("piece vertex lookup");
    return static_cast<int>(it - ln.mid.begin()) + 1;
  }
  int vAt(const Line& ln, int i) const {
    if (i == 0) return ln.a;
    if (i == static_cast<int>(ln.mid.size()) + 1) return ln.b;
    return ln.mid[static_cast<size_t>(i - 1)].second;
  }
  // expand pieces to a closed vertex ring; arcOf[i]: arc of segment i -> i+1
  void expand(const Piece* ps, int n, std::vector<int>& vs, std::vector<int>& arcOf) const {
    vs.clear();
    arcOf.clear();
    for (int k = 0; k < n; ++k) {
      const Line& ln = lines[ps[k].line];
      const int i0 = idxOn(ps[k].line, ps[k].from), i1 = idxOn(ps[k].line, ps[k].to);
      const int st = i1 > i0 ? 1 : -1;
      for (int i = i0; i != i1; i += st) {
        vs.push_back(vAt(ln, i));
        arcOf.push_back(ln.arc);
      }
    }
  }
  int addParcel(uint8_t culture, double px, double py, int block, const std::vector<Piece>* ring) {
    Parcel p;
    p.culture = culture;
    p.px = px;
    p.py = py;
    p.block = block;
    if (ring) {
      p.ringOff = static_cast<int>(ringPool.size());
      p.ringLen = static_cast<int>(ring->size());
      ringPool.insert(ringPool.end(), ring->begin(), ring->end());
    }
    parcels.push_back(p);
    return static_cast<int>(parcels.size()) - 1;
  }

  // ================================================== layout numbers
  void layoutNumbers() {
    Rng R(mix(seed, 0x4C41594FULL, static_cast<uint64_t>(nb) * 7919ULL + static_cast<uint64_t>(nInt)));
    names = NameGen(mix(seed, 0x4E414D45ULL));
    Lmin = 60;
    Lmax = small ? 110 : 200;
    Lmean = small ? 80 : 150;
    gaps.assign(static_cast<size_t>(nb) + 1, GapL());
    int c0 = -100;
    if (nb >= 2) {
      c0 = nb <= 5 ? nb / 2 : R.range(nb / 3, (2 * nb) / 3);
      for (int c = c0; c >= 1; c -= R.range(9, 13)) gaps[static_cast<size_t>(c)].canal = true;
      for (int c = c0 + R.range(9, 13); c <= nb - 1; c += R.range(9, 13)) gaps[static_cast<size_t>(c)].canal = true;
      if (messy) riverGap = c0;
    }
    bool anyMain = false;
    if (nb >= 5) {
      const int m0 = R.range(1, nb - 1);
      for (int g = 1; g <= nb - 1; ++g) {
        if (((g - m0) % 8 + 8) % 8 != 0) continue;
        const bool near = gaps[static_cast<size_t>(g)].canal || gaps[static_cast<size_t>(g - 1)].canal ||
                          gaps[static_cast<size_t>(g + 1)].canal;
        if (!near) {
          gaps[static_cast<size_t>(g)].main = true;
          anyMain = true;
        }
      }
    }
    thr.assign(static_cast<size_t>(nInt) + 1, ThroughL());
    if (nInt >= 2) {
      const int v0 = R.range(1, nInt - 1);
      for (int i = 1; i <= nInt - 1; ++i)
        if (((i - v0) % 6 + 6) % 6 == 0) {
          thr[static_cast<size_t>(i)].main = true;
          anyMain = true;
        }
    }
    if (!anyMain) gaps[0].main = true;
    for (int g = 0; g <= nb; ++g) {
      GapL& G = gaps[static_cast<size_t>(g)];
      Rng Rg(mix(seed, 0x47415057ULL, static_cast<uint64_t>(g)));
      if (G.canal) {
        G.wq1 = Rg.uni(8, 12);
        G.wc = Rg.uni(15, 30);
        G.wq2 = Rg.uni(8, 12);
        if (g == riverGap) {
          Rng Rr(mix(seed, 0x52495652ULL));
          G.wc = Rr.uni(38, 60);
        }
        G.w = G.wq1 + G.wc + G.wq2;
      } else if (G.main) {
        G.w = Rg.uni(20, 30);
      } else if (g == 0 || g == nb) {
        G.w = Rg.uni(9, 14);
      } else {
        G.w = Rg.uni(8, 14);
      }
    }
    std::vector<double> D(static_cast<size_t>(nb));
    for (size_t b = 0; b < D.size(); ++b) {
      Rng Rb(mix(seed, 0x42414E44ULL, b));
      D[b] = small ? Rb.uni(40, 64) : 40 + 40 * (Rb.u01() + Rb.u01());
    }
    Rng Rbelt(mix(seed, 0x42454C54ULL));
    const double beltB = small ? Rbelt.uni(30, 60) : Rbelt.uni(40, 140);
    const double beltT = small ? Rbelt.uni(30, 60) : Rbelt.uni(40, 140);
    const double beltL = small ? Rbelt.uni(30, 60) : Rbelt.uni(40, 140);
    const double beltR = small ? Rbelt.uni(30, 60) : Rbelt.uni(40, 140);
    bands.assign(static_cast<size_t>(nb), BandL());
    double y = beltB;
    Y0 = y;
    for (int g = 0; g <= nb; ++g) {
      GapL& G = gaps[static_cast<size_t>(g)];
      G.ylo = y;
      if (G.canal) {
        G.q1 = y + G.wq1;
        G.q2 = G.q1 + G.wc;
        y = G.q2 + G.wq2;
      } else {
        y += G.w;
      }
      G.yhi = y;
      if (g < nb) {
        bands[static_cast<size_t>(g)].y0 = y;
        y += D[static_cast<size_t>(g)];
        bands[static_cast<size_t>(g)].y1 = y;
      }
    }
    Y1 = y;
    H = Y1 + beltT;
    for (int b = 0; b < nb; ++b) {
      const GapL& gb = gaps[static_cast<size_t>(b)];
      const GapL& gt = gaps[static_cast<size_t>(b) + 1];
      bands[static_cast<size_t>(b)].ycb = gb.canal ? (gb.q2 + gb.yhi) / 2 : (gb.ylo + gb.yhi) / 2;
      bands[static_cast<size_t>(b)].yct = gt.canal ? (gt.ylo + gt.q1) / 2 : (gt.ylo + gt.yhi) / 2;
    }
    // through streets
    std::vector<double> base(static_cast<size_t>(nInt) + 1);
    for (int i = 0; i <= nInt; ++i) {
      ThroughL& T = thr[static_cast<size_t>(i)];
      Rng Rt(mix(seed, 0x54485257ULL, static_cast<uint64_t>(i)));
      T.w = T.main ? Rt.uni(20, 30) : Rt.uni(9, 14);
    }
    X0 = beltL;
    base[0] = X0 + thr[0].w / 2;
    for (int i = 1; i <= nInt; ++i) {
      const double wavg = 11.0;
      Rng Rs(mix(seed, 0x54485253ULL, static_cast<uint64_t>(i)));
      double S = bpi * (Lmean + wavg) * Rs.uni(0.88, 1.12);
      S = std::max(S, Lmin + 8 + (thr[static_cast<size_t>(i)].w + thr[static_cast<size_t>(i) - 1].w) / 2);
      base[static_cast<size_t>(i)] = base[static_cast<size_t>(i) - 1] + S;
    }
    X1 = base[static_cast<size_t>(nInt)] + thr[static_cast<size_t>(nInt)].w / 2;
    W = X1 + beltR;
    for (int i = 0; i <= nInt; ++i) {
      ThroughL& T = thr[static_cast<size_t>(i)];
      T.x.assign(static_cast<size_t>(nb) + 1, base[static_cast<size_t>(i)]);
      if (i == 0 || i == nInt) continue;
      const double lim = std::min(12.0, 0.06 * std::min(base[static_cast<size_t>(i)] - base[static_cast<size_t>(i) - 1],
                                                        base[static_cast<size_t>(i) + 1] - base[static_cast<size_t>(i)]));
      double d = 0;
      Rng Rd(mix(seed, 0x44524654ULL, static_cast<uint64_t>(i)));
      for (int g = 0; g <= nb; ++g) {
        if (Rd.chance(0.4)) d += Rd.uni(-5, 5);
        d = std::max(-lim, std::min(lim, d));
        T.x[static_cast<size_t>(g)] = base[static_cast<size_t>(i)] + d;
      }
    }
    for (auto& T : thr) T.name = names.make(T.main ? 1 : 0);
    for (int g = 0; g <= nb; ++g) {
      GapL& G = gaps[static_cast<size_t>(g)];
      if (G.canal) {
        G.name = names.make(2);
        G.name2 = names.make(2);
        G.canalName = names.make(g == riverGap ? 4 : 3);
      } else {
        G.name = names.make(G.main ? 1 : 0);
      }
    }
    // streets per band
    for (int b = 0; b < nb; ++b) {
      BandL& Bd = bands[static_cast<size_t>(b)];
      const BandL* below = (b > 0 && !gaps[static_cast<size_t>(b)].canal) ? &bands[static_cast<size_t>(b) - 1] : nullptr;
      for (int i = 0; i <= nInt; ++i) {
        const ThroughL& T = thr[static_cast<size_t>(i)];
        VSt v;
        v.xb = T.x[static_cast<size_t>(b)];
        v.xt = T.x[static_cast<size_t>(b) + 1];
        v.w = T.w;
        v.through = i;
        v.main = T.main;
        v.name = T.name;
        Bd.st.push_back(v);
        if (i == nInt) break;
        Rng R(mix(seed, 0x42535452ULL, static_cast<uint64_t>(b) * 1000003ULL + static_cast<uint64_t>(i)));
        const ThroughL& T2 = thr[static_cast<size_t>(i) + 1];
        const double xa = v.xb + T.w / 2, xz = T2.x[static_cast<size_t>(b)] - T2.w / 2;
        const double xat = v.xt + T.w / 2, xzt = T2.x[static_cast<size_t>(b) + 1] - T2.w / 2;
        const double S = xz - xa;
        const double wm = 11.0;
        int kmin = static_cast<int>(std::ceil((S + wm) / (Lmax + wm)));
        int kmax = static_cast<int>(std::floor((S + wm) / (Lmin + wm)));
        kmin = std::max(1, kmin);
        kmax = std::max(kmin, kmax);
        int k = static_cast<int>(std::lround((S + wm) / (Lmean + wm)));
        k = std::max(kmin, std::min(kmax, k + R.range(-1, 1)));
        // most streets carry on across the E-W street (a crossing); the rest
        // are placed afresh and end there (T-junctions)
        std::vector<const VSt*> inh;
        const bool inherit = below && R.chance(0.55);
        if (inherit) {
          for (const VSt& o : below->st)
            if (o.through < 0 && o.xt > xa && o.xt < xz) inh.push_back(&o);
          k = static_cast<int>(inh.size()) + 1;
        }
        if (k <= 1) continue;
        // inner streets
        std::vector<double> wv(static_cast<size_t>(k) - 1), Lv(static_cast<size_t>(k)), xs(static_cast<size_t>(k) - 1),
            xts(static_cast<size_t>(k) - 1);
        for (int attempt = 0; attempt < 12 && !inherit; ++attempt) {
          double sw = 0, sr = 0;
          for (auto& w : wv) sw += (w = R.uni(8, 14));
          for (auto& l : Lv) sr += (l = R.uni(0.7, 1.3));
          bool ok = true;
          for (auto& l : Lv) {
            l = (S - sw) * l / sr;
            if (l < Lmin - 2 || l > Lmax + 5) ok = false;
          }
          if (ok || attempt == 11) break;
        }
        double x = xa;
        for (int j = 0; j < k - 1 && !inherit; ++j) {
          x += Lv[static_cast<size_t>(j)];
          xs[static_cast<size_t>(j)] = x + wv[static_cast<size_t>(j)] / 2;
          x += wv[static_cast<size_t>(j)];
        }
        for (int j = 0; j < k - 1 && inherit; ++j) {
          xs[static_cast<size_t>(j)] = inh[static_cast<size_t>(j)]->xt;
          wv[static_cast<size_t>(j)] = inh[static_cast<size_t>(j)]->w;
        }
        // snap to (or keep 45 m away from) the streets ending on this E-W street from below
        if (below && !inherit) {
          for (int j = 0; j < k - 1; ++j) {
            double best = 1e300;
            for (const VSt& o : below->st)
              if (o.through < 0 && std::fabs(o.xt - xs[static_cast<size_t>(j)]) < std::fabs(best - xs[static_cast<size_t>(j)]))
                best = o.xt;
            const double dx = xs[static_cast<size_t>(j)] - best;
            if (std::fabs(dx) >= 45) continue;
            const double lo = (j == 0 ? xa : xs[static_cast<size_t>(j) - 1] + wv[static_cast<size_t>(j) - 1] / 2) +
                              wv[static_cast<size_t>(j)] / 2 + Lmin - 10;
            const double hi = (j == k - 2 ? xz : xs[static_cast<size_t>(j) + 1] - wv[static_cast<size_t>(j) + 1] / 2) -
                              wv[static_cast<size_t>(j)] / 2 - (Lmin - 10);
            const double push = best + (dx >= 0 ? 45.0 : -45.0);
            const bool okPush = push >= lo && push <= hi, okSnap = best >= lo && best <= hi;
            if (okSnap && (!okPush || R.chance(0.7)))
              xs[static_cast<size_t>(j)] = best;
            else if (okPush)
              xs[static_cast<size_t>(j)] = push;
          }
        }
        for (int j = 0; j < k - 1; ++j) {
          // top end: same offset as the through streets' drift, plus an optional slant
          const double fr = (xs[static_cast<size_t>(j)] - xa) / (xz - xa);
          double xt = xat + fr * (xzt - xat);
          if (R.chance(0.35)) xt += R.uni(-7, 7);
          xts[static_cast<size_t>(j)] = xt;
        }
        for (int j = 0; j < k - 1; ++j) {
          // keep blocks long enough at the top
          const double prevT = j == 0 ? xat : xts[static_cast<size_t>(j) - 1] + wv[static_cast<size_t>(j) - 1] / 2;
          if (xts[static_cast<size_t>(j)] - wv[static_cast<size_t>(j)] / 2 - prevT < Lmin - 12) {
            const double fr = (xs[static_cast<size_t>(j)] - xa) / (xz - xa);
            xts[static_cast<size_t>(j)] = xat + fr * (xzt - xat);
          }
          VSt s;
          s.xb = xs[static_cast<size_t>(j)];
          s.xt = xts[static_cast<size_t>(j)];
          s.w = wv[static_cast<size_t>(j)];
          s.through = -1;
          s.main = false;
          s.name = inherit ? inh[static_cast<size_t>(j)]->name : names.make(0);
          Bd.st.push_back(s);
        }
      }
    }
    // blocks
    blocks.clear();
    for (int b = 0; b < nb; ++b) {
      BandL& Bd = bands[static_cast<size_t>(b)];
      Bd.firstBlock = static_cast<int>(blocks.size());
      for (size_t k = 0; k + 1 < Bd.st.size(); ++k) {
        BlockL B;
        B.band = b;
        B.k = static_cast<int>(k);
        B.y0 = Bd.y0;
        B.y1 = Bd.y1;
        const VSt& a = Bd.st[k];
        const VSt& c = Bd.st[k + 1];
        B.xl0 = stX(Bd, a, B.y0) + stOff(Bd, a);
        B.xl1 = stX(Bd, a, B.y1) + stOff(Bd, a);
        B.xr0 = stX(Bd, c, B.y0) - stOff(Bd, c);
        B.xr1 = stX(Bd, c, B.y1) - stOff(Bd, c);
        Rng Rk(mix(seed, 0x424C4B52ULL, static_cast<uint64_t>(b) * 1000003ULL + k));
        for (double& r : B.r) r = Rk.chance(0.22) ? Rk.uni(3, 8) : 0.0;
        blocks.push_back(B);
      }
    }
    // parks: about one per 120 blocks, not at the town edge when possible
    const int nbl = static_cast<int>(blocks.size());
    if (nbl >= 4) {
      int np = std::max(1, nbl / 120);
      for (int tries = 0; np > 0 && tries < 50 * nbl; ++tries) {
        const int bi = R.range(0, nbl - 1);
        BlockL& B = blocks[static_cast<size_t>(bi)];
        const int nIn = static_cast<int>(bands[static_cast<size_t>(B.band)].st.size()) - 1;
        const bool edge = B.band == 0 || B.band == nb - 1 || B.k == 0 || B.k == nIn - 1;
        if (B.park || (edge && tries < 20 * nbl)) continue;
        B.park = true;
        --np;
      }
    }
    // districts
    int resBlocks = 0;
    for (auto& B : blocks) resBlocks += B.park ? 0 : 1;
    const double estAddr = resBlocks * (small ? 18.0 : 34.0);
    const double T = std::max(400.0, std::min(3500.0, targetN / 4.0));
    const int nd = std::max(1, static_cast<int>(std::lround(estAddr / T)));
    const double ux = X1 - X0, uy = Y1 - Y0;
    ndx = std::max(1, static_cast<int>(std::lround(std::sqrt(nd * ux / uy))));
    ndy = std::max(1, static_cast<int>(std::lround(static_cast<double>(nd) / ndx)));
    ndy = std::min(ndy, nb);
    secNX = (ndx + 1) / 2;
    secNY = (ndy + 1) / 2;
    const int ndist = ndx * ndy;
    distStyle.assign(static_cast<size_t>(ndist), 0);
    distNum.assign(static_cast<size_t>(ndist), 0);
    distCount.assign(static_cast<size_t>(ndist), 0);
    const int base4 = 1011 + R.range(0, std::max(0, 8000 - 2 * ndist));
    for (int d = 0; d < ndist; ++d) {
      const double u = R.u01();
      distStyle[static_cast<size_t>(d)] = u < 0.6 ? 0 : (u < 0.88 ? 1 : 2);
      distNum[static_cast<size_t>(d)] = base4 + d;
    }
    nextSpare = base4 + ndist;
    for (auto& B : blocks) {
      const double cx = (B.xl0 + B.xr1) / 2;
      int dx = static_cast<int>((cx - X0) / ux * ndx);
      dx = std::max(0, std::min(ndx - 1, dx));
      int dy = B.band * ndy / nb;
      B.district = dy * ndx + dx;
    }
  }
  static double stSlope(const BandL& Bd, const VSt& s) { return (s.xt - s.xb) / (Bd.yct - Bd.ycb); }
  static double stX(const BandL& Bd, const VSt& s, double y) { return s.xb + stSlope(Bd, s) * (y - Bd.ycb); }
  static double stOff(const BandL& Bd, const VSt& s) {
    const double sl = stSlope(Bd, s);
    return s.w / 2 * std::sqrt(1 + sl * sl);
  }
  int sectionOf(double x, double y) const {
    int sx = static_cast<int>((x - X0) / (X1 - X0) * secNX);
    int sy = static_cast<int>((y - Y0) / (Y1 - Y0) * secNY);
    sx = std::max(0, std::min(secNX - 1, sx));
    sy = std::max(0, std::min(secNY - 1, sy));
    return sy * secNX + sx;
  }

  // ================================================== frame
  // outer boundary, the lines between the urban area and the belt of fields,
  // main roads and canals through the belt, bridges and canal edges.
  void makeFrame() {
    const int c00 = newV(0, 0), cW0 = newV(W, 0), cWH = newV(W, H), c0H = newV(0, H);
    for (int v : {c00, cW0, cWH, c0H}) forced[static_cast<size_t>(v)] = 1;
    cor[0] = c00;
    cor[1] = cW0;
    cor[2] = cWH;
    cor[3] = c0H;
    evMap[{0.0, 0.0}] = c00;
    evMap[{W, 0.0}] = cW0;
    evMap[{W, H}] = cWH;
    evMap[{0.0, H}] = c0H;
    Lob = newLine(c00, cW0);
    Lor = newLine(cW0, cWH);
    Lot = newLine(c0H, cWH);
    Lol = newLine(c00, c0H);
    struct Obs {
      double lo, hi;
    };
    std::vector<Obs> oy, oxb, oxt;
    for (int g = 0; g <= nb; ++g) {
      GapL& G = gaps[static_cast<size_t>(g)];
      if (G.main) {
        oy.push_back({G.ylo, G.yhi});
        G.beltSL = newLine(ev(0, G.ylo, Lol, false), ev(X0, G.ylo));
        G.beltNL = newLine(ev(0, G.yhi, Lol, false), ev(X0, G.yhi));
        G.beltSR = newLine(ev(X1, G.ylo), ev(W, G.ylo, Lor, false));
        G.beltNR = newLine(ev(X1, G.yhi), ev(W, G.yhi, Lor, false));
      }
      if (G.canal) {
        oy.push_back({G.q1, G.q2});
        G.beltSL = newLine(ev(0, G.q1, Lol, false), ev(X0, G.q1));
        G.beltNL = newLine(ev(0, G.q2, Lol, false), ev(X0, G.q2));
        G.beltSR = newLine(ev(X1, G.q1), ev(W, G.q1, Lor, false));
        G.beltNR = newLine(ev(X1, G.q2), ev(W, G.q2, Lor, false));
        G.bL.resize(static_cast<size_t>(nInt) + 1);
        G.bR.resize(static_cast<size_t>(nInt) + 1);
        for (int i = 0; i <= nInt; ++i) {
          const ThroughL& T = thr[static_cast<size_t>(i)];
          const double x = T.x[static_cast<size_t>(g)];
          G.bL[static_cast<size_t>(i)] = i == 0 ? X0 : x - T.w / 2;
          G.bR[static_cast<size_t>(i)] = i == nInt ? X1 : x + T.w / 2;
          G.brLl.push_back(newLine(ev(G.bL[static_cast<size_t>(i)], G.q1), ev(G.bL[static_cast<size_t>(i)], G.q2)));
          G.brLr.push_back(newLine(ev(G.bR[static_cast<size_t>(i)], G.q1), ev(G.bR[static_cast<size_t>(i)], G.q2)));
        }
        for (int i = 0; i < nInt; ++i) {
          const double a = G.bR[static_cast<size_t>(i)], b = G.bL[static_cast<size_t>(i) + 1];
          G.canalS.push_back({a, b, newLine(ev(a, G.q1), ev(b, G.q1))});
          G.canalN.push_back({a, b, newLine(ev(a, G.q2), ev(b, G.q2))});
        }
      }
    }
    for (int i = 0; i <= nInt; ++i) {
      ThroughL& T = thr[static_cast<size_t>(i)];
      if (!T.main) continue;
      const double xb = T.x[0], xt = T.x[static_cast<size_t>(nb)];
      oxb.push_back({xb - T.w / 2, xb + T.w / 2});
      oxt.push_back({xt - T.w / 2, xt + T.w / 2});
      T.tvWb = newLine(ev(xb - T.w / 2, 0, Lob, true), ev(xb - T.w / 2, Y0));
      T.tvEb = newLine(ev(xb + T.w / 2, 0, Lob, true), ev(xb + T.w / 2, Y0));
      T.tvWt = newLine(ev(xt - T.w / 2, Y1), ev(xt - T.w / 2, H, Lot, true));
      T.tvEt = newLine(ev(xt + T.w / 2, Y1), ev(xt + T.w / 2, H, Lot, true));
    }
    // the vertical lines x = X0 and x = X1 (urban edge, belt corners)
    for (int side = 0; side < 2; ++side) {
      const double X = side == 0 ? X0 : X1;
      std::vector<double> e = {0, Y0, Y1, H};
      for (auto& o : oy) {
        e.push_back(o.lo);
        e.push_back(o.hi);
      }
      std::sort(e.begin(), e.end());
      e.erase(std::unique(e.begin(), e.end()), e.end());
      for (size_t k = 0; k + 1 < e.size(); ++k) {
        const double ya = e[k], yb = e[k + 1];
        bool inside = false;
        for (auto& o : oy)
          if (o.lo <= ya && yb <= o.hi) inside = true;
        if (inside) continue;
        const int va = ya == 0 ? ev(X, 0, Lob, true) : ev(X, ya);
        const int vb = yb == H ? ev(X, H, Lot, true) : ev(X, yb);
        const int L = newLine(va, vb);
        (side == 0 ? beltLE : beltRE).push_back({ya, yb, L});
        if (ya >= Y0 && yb <= Y1) (side == 0 ? urbL : urbR).push_back({ya, yb, L});
      }
    }
    // the horizontal lines y = Y0 and y = Y1
    for (int side = 0; side < 2; ++side) {
      const double Y = side == 0 ? Y0 : Y1;
      const auto& ox = side == 0 ? oxb : oxt;
      std::vector<double> e = {X0, X1};
      for (auto& o : ox) {
        e.push_back(o.lo);
        e.push_back(o.hi);
      }
      std::sort(e.begin(), e.end());
      for (size_t k = 0; k + 1 < e.size(); ++k) {
        const double xa = e[k], xb = e[k + 1];
        bool inside = false;
        for (auto& o : ox)
          if (o.lo <= xa && xb <= o.hi) inside = true;
        if (inside) continue;
        (side == 0 ? urbB : urbT).push_back({xa, xb, newLine(ev(xa, Y), ev(xb, Y))});
      }
    }
  }

  // ================================================== blocks
  void makeBlocks() {
    for (auto& B : blocks) {
      const P2 C[4] = {{B.xl0, B.y0}, {B.xr0, B.y0}, {B.xr1, B.y1}, {B.xl1, B.y1}};
      auto nrm = [](P2 p) {
        const double l = std::hypot(p.x, p.y);
        return P2{p.x / l, p.y / l};
      };
      const P2 u1[4] = {{1, 0}, {-1, 0}, {-1, 0}, {1, 0}};
      const P2 u2[4] = {nrm({C[3].x - C[0].x, C[3].y - C[0].y}), nrm({C[2].x - C[1].x, C[2].y - C[1].y}),
                        nrm({C[1].x - C[2].x, C[1].y - C[2].y}), nrm({C[0].x - C[3].x, C[0].y - C[3].y})};
      int T1[4], T2[4];
      ArcG ag[4];
      for (int c = 0; c < 4; ++c) {
        const double r = B.r[c];
        if (r <= 0) {
          T1[c] = T2[c] = newV(C[c].x, C[c].y);
          continue;
        }
        const double th = std::acos(u1[c].x * u2[c].x + u1[c].y * u2[c].y);
        const double d = r / std::tan(th / 2);
        const P2 a{C[c].x + d * u1[c].x, C[c].y + d * u1[c].y};
        const P2 b{C[c].x + d * u2[c].x, C[c].y + d * u2[c].y};
        const P2 bis = nrm({u1[c].x + u2[c].x, u1[c].y + u2[c].y});
        const double h = r / std::sin(th / 2);
        const P2 ctr{C[c].x + bis.x * h, C[c].y + bis.y * h};
        ag[c] = ArcG{ctr.x, ctr.y, r, ctr.x - bis.x * r, ctr.y - bis.y * r};
        T1[c] = newV(a.x, a.y);
        T2[c] = newV(b.x, b.y);
        B.arcBox[c] = Box{std::min({C[c].x, a.x, b.x}) - 0.7, std::min({C[c].y, a.y, b.y}) - 0.7,
                          std::max({C[c].x, a.x, b.x}) + 0.7, std::max({C[c].y, a.y, b.y}) + 0.7};
      }
      B.Pb0 = T1[0];
      B.Pl0 = T2[0];
      B.Pb1 = T1[1];
      B.Pr0 = T2[1];
      B.Pt1 = T1[2];
      B.Pr1 = T2[2];
      B.Pt0 = T1[3];
      B.Pl1 = T2[3];
      B.Lb = newLine(B.Pb0, B.Pb1);
      B.Lr = newLine(B.Pr0, B.Pr1);
      B.Lt = newLine(B.Pt0, B.Pt1);
      B.Ll = newLine(B.Pl0, B.Pl1);
      for (int c = 0; c < 4; ++c)
        if (B.r[c] > 0) B.A[c] = newArcLine(T2[c], T1[c], ag[c]);
    }
  }
  Path blockRing(const BlockL& B) const {
    Path p;
    p.cyclic = true;
    pathAdd(p, B.Lb, B.Pb0, B.Pb1);
    if (B.A[1] >= 0) pathAdd(p, B.A[1], B.Pb1, B.Pr0);
    pathAdd(p, B.Lr, B.Pr0, B.Pr1);
    if (B.A[2] >= 0) pathAdd(p, B.A[2], B.Pr1, B.Pt1);
    pathAdd(p, B.Lt, B.Pt1, B.Pt0);
    if (B.A[3] >= 0) pathAdd(p, B.A[3], B.Pt0, B.Pl1);
    pathAdd(p, B.Ll, B.Pl1, B.Pl0);
    if (B.A[0] >= 0) pathAdd(p, B.A[0], B.Pl0, B.Pb0);
    return p;
  }
  const BlockL& blockAt(int band, int k) const {
    return blocks[static_cast<size_t>(bands[static_cast<size_t>(band)].firstBlock + k)];
  }

  // ================================================== streets, road graph
  int addNode(double x, double y, int kind) {
    rnodes.push_back(RNode{x, y, kind, -1});
    return static_cast<int>(rnodes.size()) - 1;
  }
  int addStreet(double x0, double y0, double x1, double y1, double w, int name) {
    streets.push_back(StreetSeg{x0, y0, x1, y1, w, name});
    return static_cast<int>(streets.size()) - 1;
  }
  static const Entry* findEntry(const std::vector<Entry>& es, double x) {
    auto it = std::upper_bound(es.begin(), es.end(), x, [](double v, const Entry& e) { return v < e.lo; });
    if (it == es.begin()) return nullptr;
    --it;
    return (x > it->lo && x < it->hi) ? &*it : nullptr;
  }
  void makeStrips() {
    const double clr = 3.0;
    for (int g = 0; g <= nb; ++g) {
      GapL& G = gaps[static_cast<size_t>(g)];
      const int nsub = G.canal ? 2 : 1;
      for (int q = 0; q < nsub; ++q) {
        Strip s;
        s.gap = g;
        s.main = G.main;
        s.ylo = G.canal ? (q == 0 ? G.ylo : G.q2) : G.ylo;
        s.yhi = G.canal ? (q == 0 ? G.q1 : G.yhi) : G.yhi;
        s.yc = (s.ylo + s.yhi) / 2;
        s.w = s.yhi - s.ylo;
        s.xs = G.main ? 0 : X0;
        s.xe = G.main ? W : X1;
        s.name = G.canal ? (q == 0 ? G.name : G.name2) : G.name;
        const bool southBand = g > 0 && (!G.canal || q == 0);
        const bool northBand = g < nb && (!G.canal || q == 1);
        if (southBand) {
          const BandL& Bd = bands[static_cast<size_t>(g) - 1];
          for (size_t k = 0; k + 1 < Bd.st.size(); ++k) {
            const BlockL& B = blockAt(g - 1, static_cast<int>(k));
            s.S.push_back({vx[static_cast<size_t>(B.Pt0)].x, vx[static_cast<size_t>(B.Pt1)].x, B.Lt});
          }
        } else if (g == 0) {
          s.S = urbB;
        } else {
          s.S = G.canalN;
        }
        if (northBand) {
          for (size_t k = 0; k + 1 < bands[static_cast<size_t>(g)].st.size(); ++k) {
            const BlockL& B = blockAt(g, static_cast<int>(k));
            s.N.push_back({vx[static_cast<size_t>(B.Pb0)].x, vx[static_cast<size_t>(B.Pb1)].x, B.Lb});
          }
        } else if (g == nb) {
          s.N = urbT;
        } else {
          s.N = G.canalS;
        }
        if (G.main) {
          s.S.push_back({0, X0, G.beltSL});
          s.S.push_back({X1, W, G.beltSR});
          s.N.push_back({0, X0, G.beltNL});
          s.N.push_back({X1, W, G.beltNR});
        }
        auto byLo = [](const Entry& a, const Entry& b) { return a.lo < b.lo; };
        std::sort(s.S.begin(), s.S.end(), byLo);
        std::sort(s.N.begin(), s.N.end(), byLo);
        // junctions
        std::vector<std::pair<double, int>> js;  // x, encoded street (band*65536+k)*2+top
        if (southBand) {
          const BandL& Bd = bands[static_cast<size_t>(g) - 1];
          for (size_t k = 0; k < Bd.st.size(); ++k) js.push_back({Bd.st[k].xt, ((g - 1) * 65536 + static_cast<int>(k)) * 2 + 1});
        }
        if (northBand) {
          const BandL& Bd = bands[static_cast<size_t>(g)];
          for (size_t k = 0; k < Bd.st.size(); ++k) js.push_back({Bd.st[k].xb, (g * 65536 + static_cast<int>(k)) * 2});
        }
        std::sort(js.begin(), js.end());
        if (G.main) {
          s.jx.push_back(0);
          s.jn.push_back(addNode(0, s.yc, RN_TERM));
        }
        for (size_t i = 0; i < js.size(); ++i) {
          if (i == 0 || js[i].first != js[i - 1].first) {
            s.jx.push_back(js[i].first);
            s.jn.push_back(addNode(js[i].first, s.yc, RN_JUNC));
          }
          const int code = js[i].second;
          VSt& v = bands[static_cast<size_t>(code / 2 / 65536)].st[static_cast<size_t>(code / 2 % 65536)];
          (code & 1 ? v.nodeTop : v.nodeBot) = s.jn.back();
        }
        if (G.main) {
          s.jx.push_back(W);
          s.jn.push_back(addNode(W, s.yc, RN_TERM));
        }
        const int si = static_cast<int>(strips.size());
        if (!G.canal || q == 0) G.stripS = si;
        if (!G.canal || q == 1) G.stripN = si;
        s.clLine = newLine(newV(s.xs, s.yc), newV(s.xe, s.yc), false);
        for (size_t i = 0; i + 1 < s.jx.size(); ++i) {
          RSeg r;
          r.n0 = s.jn[i];
          r.n1 = s.jn[i + 1];
          r.kind = (rnodes[static_cast<size_t>(r.n0)].kind == RN_TERM || rnodes[static_cast<size_t>(r.n1)].kind == RN_TERM) ? RS_TH : RS_H;
          r.axis = 0;
          r.street = addStreet(s.jx[i], s.yc, s.jx[i + 1], s.yc, s.w, s.name);
          s.segAfter.push_back(r.street);
          const double lo = s.jx[i], hi = s.jx[i + 1], m = (lo + hi) / 2;
          const Entry* eS = findEntry(s.S, m);
          const Entry* eN = findEntry(s.N, m);
          if (eS && eN) {
            r.lineA = eS->line;
            r.lineB = eN->line;
            r.flo = std::max({lo, eS->lo, eN->lo}) + clr;
            r.fhi = std::min({hi, eS->hi, eN->hi}) - clr;
            r.feasible = r.fhi - r.flo >= 3;
          }
          rsegs.push_back(r);
        }
        strips.push_back(s);
      }
    }
    // north-south street segments
    for (int b = 0; b < nb; ++b) {
      BandL& Bd = bands[static_cast<size_t>(b)];
      const int ns = static_cast<int>(Bd.st.size());
      for (int k = 0; k < ns; ++k) {
        VSt& v = Bd.st[static_cast<size_t>(k)];
        v.street = addStreet(v.xb, Bd.ycb, v.xt, Bd.yct, v.w, v.name);
        v.clLine = newLine(newV(v.xb, Bd.ycb), newV(v.xt, Bd.yct), false);
        RSeg r;
        r.n0 = v.nodeBot;
        r.n1 = v.nodeTop;
        r.kind = RS_V;
        r.axis = 1;
        r.street = v.street;
        double wlo, whi, elo, ehi;
        if (k == 0) {
          const Entry* e = findEntry(urbL, (Bd.y0 + Bd.y1) / 2);
          if (!e) die("urban line");
          r.lineA = e->line;
          wlo = e->lo;
          whi = e->hi;
        } else {
          const BlockL& B = blockAt(b, k - 1);
          r.lineA = B.Lr;
          wlo = vx[static_cast<size_t>(B.Pr0)].y;
          whi = vx[static_cast<size_t>(B.Pr1)].y;
        }
        if (k == ns - 1) {
          const Entry* e = findEntry(urbR, (Bd.y0 + Bd.y1) / 2);
          if (!e) die("urban line");
          r.lineB = e->line;
          elo = e->lo;
          ehi = e->hi;
        } else {
          const BlockL& B = blockAt(b, k);
          r.lineB = B.Ll;
          elo = vx[static_cast<size_t>(B.Pl0)].y;
          ehi = vx[static_cast<size_t>(B.Pl1)].y;
        }
        r.flo = std::max({Bd.y0, wlo, elo}) + clr;
        r.fhi = std::min({Bd.y1, whi, ehi}) - clr;
        r.feasible = r.fhi - r.flo >= 3;
        rsegs.push_back(r);
      }
    }
    // bridges and the canal centreline
    for (int g = 1; g < nb; ++g) {
      GapL& G = gaps[static_cast<size_t>(g)];
      if (!G.canal) continue;
      const BandL& Bs = bands[static_cast<size_t>(g) - 1];
      const BandL& Bn = bands[static_cast<size_t>(g)];
      const double ycS = strips[static_cast<size_t>(G.stripS)].yc, ycN = strips[static_cast<size_t>(G.stripN)].yc;
      const double ym = (G.q1 + G.q2) / 2;
      std::vector<double> cx;
      cx.push_back(0);
      for (int i = 0; i <= nInt; ++i) {
        const VSt* vs = nullptr;
        const VSt* vn = nullptr;
        for (auto& v : Bs.st)
          if (v.through == i) vs = &v;
        for (auto& v : Bn.st)
          if (v.through == i) vn = &v;
        const ThroughL& T = thr[static_cast<size_t>(i)];
        const double x = T.x[static_cast<size_t>(g)];
        cx.push_back(x);
        const int bn = addNode(x, ym, RN_BRIDGE);
        G.brNode.push_back(bn);
        const int st = addStreet(x, ycS, x, ycN, T.w, T.name);
        RSeg a;
        a.n0 = vs->nodeTop;
        a.n1 = bn;
        a.kind = RS_BRS;
        a.street = st;
        a.feasible = true;
        a.va = ev(G.bL[static_cast<size_t>(i)], G.q1);
        a.vb = ev(G.bR[static_cast<size_t>(i)], G.q1);
        G.brS.push_back(static_cast<int>(rsegs.size()));
        G.brN.push_back(static_cast<int>(rsegs.size()) + 1);
        rsegs.push_back(a);
        RSeg c = a;
        c.n0 = bn;
        c.n1 = vn->nodeBot;
        c.kind = RS_BRN;
        c.va = ev(G.bL[static_cast<size_t>(i)], G.q2);
        c.vb = ev(G.bR[static_cast<size_t>(i)], G.q2);
        rsegs.push_back(c);
      }
      cx.push_back(W);
      for (size_t i = 0; i + 1 < cx.size(); ++i) {
        addStreet(cx[i], ym, cx[i + 1], ym, G.wc, G.canalName);
        ++(g == riverGap ? riverStreets : canalStreets);
      }
    }
    // main north-south roads through the belts
    for (int i = 0; i <= nInt; ++i) {
      ThroughL& T = thr[static_cast<size_t>(i)];
      if (!T.main) continue;
      const VSt* v0 = nullptr;
      const VSt* v1 = nullptr;
      for (auto& v : bands[0].st)
        if (v.through == i) v0 = &v;
      for (auto& v : bands[static_cast<size_t>(nb) - 1].st)
        if (v.through == i) v1 = &v;
      const double xb = T.x[0], xt = T.x[static_cast<size_t>(nb)];
      const int tb = addNode(xb, 0, RN_TERM), tt = addNode(xt, H, RN_TERM);
      const double yc0 = strips[static_cast<size_t>(gaps[0].stripN)].yc;
      const double ycT = strips[static_cast<size_t>(gaps[static_cast<size_t>(nb)].stripS)].yc;
      RSeg a;
      a.n0 = tb;
      a.n1 = v0->nodeBot;
      a.kind = RS_TV;
      a.axis = 1;
      a.street = addStreet(xb, 0, xb, yc0, T.w, T.name);
      a.lineA = T.tvWb;
      a.lineB = T.tvEb;
      a.flo = clr;
      a.fhi = Y0 - clr;
      a.feasible = a.fhi - a.flo >= 3;
      rsegs.push_back(a);
      RSeg c = a;
      c.n0 = v1->nodeTop;
      c.n1 = tt;
      c.street = addStreet(xt, ycT, xt, H, T.w, T.name);
      c.lineA = T.tvWt;
      c.lineB = T.tvEt;
      c.flo = Y1 + clr;
      c.fhi = H - clr;
      c.feasible = c.fhi - c.flo >= 3;
      rsegs.push_back(c);
    }
  }

  // ================================================== block subdivision
  struct Div {  // a boundary between two neighbouring row parcels, front to back
    int path = -1;  // local path; -1: the block ring
    std::vector<int> ln;
    int front = -1, back = -1;
    int kind = 0;  // 0: straight from (xf,yf) to (xb,yb); 1: jog at jy
    double xf = 0, yf = 0, xb = 0, yb = 0, jy = 0;
    double splitY = -1e9;
    double xAt(double y) const {
      if (kind == 1) return ((y - jy) * (yb - yf) <= 0) ? xf : xb;
      return xf + (xb - xf) * (y - yf) / (yb - yf);
    }
    void xRange(double ya, double yb2, double& mn, double& mx) const {
      if (ya > yb2) std::swap(ya, yb2);
      if (kind == 1 && jy >= ya && jy <= yb2) {
        mn = std::min(xf, xb);
        mx = std::max(xf, xb);
        return;
      }
      const double a = xAt(ya), b = xAt(yb2);
      mn = std::min(a, b);
      mx = std::max(a, b);
    }
  };
  struct Back {  // back line between the two rows, left to right
    int path = -1;
    std::vector<int> ln;
    std::vector<P2> pts;
    std::vector<int> pv;  // vertex ids of pts
    int vl = -1, vr = -1;
    double yAt(double x) const {
      for (size_t k = 0; k + 1 < pts.size(); ++k)
        if (x <= pts[k + 1].x || k + 2 == pts.size())
          return pts[k].y + (pts[k + 1].y - pts[k].y) * (x - pts[k].x) / (pts[k + 1].x - pts[k].x);
      return pts.back().y;
    }
  };
  struct BCtx {
    BlockL* B = nullptr;
    int bi = 0;
    Path ring;
    std::vector<Path> paths;
    const Style* st = nullptr;
    bool hL = false, hR = false, dbl = false;
    double EL = 0, ER = 0;
    int HL = -1, HR = -1, HLb = -1, HLt = -1, HRb = -1, HRt = -1, pHL = -1, pHR = -1;
    std::vector<double> hlAvoid, hrAvoid;
    Back bks, bkn;
    std::vector<double> backS, backN;  // back x used on bks / bkn
    std::vector<Box> avoid;
  };
  void mvC(std::vector<Piece>& r, const BCtx& C, int carrier, int u, int w) const {
    mv(r, carrier < 0 ? C.ring : C.paths[static_cast<size_t>(carrier)], u, w);
  }
  int regDiv(const Div& d, double y) {
    for (int L : d.ln) {
      const double ya = vx[static_cast<size_t>(lines[static_cast<size_t>(L)].a)].y;
      const double yb = vx[static_cast<size_t>(lines[static_cast<size_t>(L)].b)].y;
      if (y > std::min(ya, yb) + 0.05 && y < std::max(ya, yb) - 0.05) return onLineY(L, y);
    }
    die("split point not on division");
  }
  int regBack(const Back& k, double x) {
    for (size_t i = 1; i + 1 < k.pts.size(); ++i)
      if (x == k.pts[i].x) return k.pv[i];
    for (size_t i = 0; i + 1 < k.pts.size(); ++i)
      if (x > k.pts[i].x + 0.05 && x < k.pts[i + 1].x - 0.05) return onLineX(k.ln[i], x);
    die("point not on back line");
  }
  static bool nearAny(double v, const std::vector<double>& xs, double d) {
    for (double x : xs)
      if (std::fabs(x - v) < d) return true;
    return false;
  }
  static double avoidVal(double v, const std::vector<double>& xs, double d, double lo, double hi) {
    if (!nearAny(v, xs, d)) return v;
    for (int k = 1; k <= 40; ++k)
      for (int sg = -1; sg <= 1; sg += 2) {
        const double c = v + sg * k * 0.4;
        if (c >= lo && c <= hi && !nearAny(c, xs, d)) return c;
      }
    return v;
  }
  // widths of consecutive parcels along a frontage of length total
  void frontages(Rng& R, double total, double w0min, double wlmin, const Style& st, bool allowApt,
                 std::vector<double>& w, int& aptIdx) const {
    const double fmin = std::max(5.0, std::min(12.0, st.fmin * f));
    const double fmax = std::max(fmin + 0.8, std::min(13.5, st.fmax * f));
    const double mean = (fmin + fmax) / 2;
    w.clear();
    aptIdx = -1;
    double w0 = w0min > 0 ? R.uni(w0min, std::max(w0min, 14.0)) : R.uni(fmin, fmax);
    double wl = wlmin > 0 ? R.uni(wlmin, std::max(wlmin, 14.0)) : R.uni(fmin, fmax);
    double M = total - w0 - wl;
    if (M < fmin) {
      const double s = total / (w0 + wl);
      w = {w0 * s, wl * s};
      if (total > 30 && w0min <= 0 && wlmin <= 0) w = {total / 3, total / 3, total / 3};
      return;
    }
    double aw = 0;
    if (allowApt && M > 36 && R.chance(small ? 0.3 : 0.12)) {
      aw = R.uni(18, std::min(34.0, M - 12));
      M -= aw;
    }
    std::vector<double> mid;
    int n = std::max(1, static_cast<int>(std::lround(M / mean)));
    for (int attempt = 0; attempt < 8; ++attempt) {
      mid.assign(static_cast<size_t>(n), 0);
      double s = 0;
      for (auto& x : mid) s += (x = R.uni(fmin, fmax));
      bool tooSmall = false, tooBig = false;
      for (auto& x : mid) {
        x *= M / s;
        if (x < 5.0) tooSmall = true;
        if (x > fmax * 1.35 + 1) tooBig = true;
      }
      if (tooSmall && n > 1)
        --n;
      else if (tooBig)
        ++n;
      else
        break;
    }
    w.push_back(w0);
    const int ai = aw > 0 ? R.range(0, static_cast<int>(mid.size())) : -1;
    for (size_t i = 0; i <= mid.size(); ++i) {
      if (static_cast<int>(i) == ai) {
        aptIdx = static_cast<int>(w.size());
        w.push_back(aw);
      }
      if (i < mid.size()) w.push_back(mid[i]);
    }
    w.push_back(wl);
  }
  // fit an axis-aligned building into rect, keeping clear of the arc boxes
  static bool fitRect(Box& b, const std::vector<Box>& avoid, double minW, double minH) {
    for (const Box& a : avoid) {
      if (a.x1 <= b.x0 || a.x0 >= b.x1 || a.y1 <= b.y0 || a.y0 >= b.y1) continue;
      Box c[4] = {{a.x1, b.y0, b.x1, b.y1}, {b.x0, b.y0, a.x0, b.y1}, {b.x0, a.y1, b.x1, b.y1}, {b.x0, b.y0, b.x1, a.y0}};
      double best = -1;
      Box bb = b;
      for (auto& k : c) {
        const double ww = k.x1 - k.x0, hh = k.y1 - k.y0;
        if (ww >= minW && hh >= minH && ww * hh > best) {
          best = ww * hh;
          bb = k;
        }
      }
      if (best < 0) return false;
      b = bb;
    }
    return b.x1 - b.x0 >= minW && b.y1 - b.y0 >= minH;
  }
  int addBldg(const Box& b, int parcel) {
    bldgs.push_back(Bldg{b.x0, b.y0, b.x1, b.y1, parcel});
    parcels[static_cast<size_t>(parcel)].bldg = static_cast<int>(bldgs.size()) - 1;
    parcels[static_cast<size_t>(parcel)].px = (b.x0 + b.x1) / 2;
    parcels[static_cast<size_t>(parcel)].py = (b.y0 + b.y1) / 2;
    return static_cast<int>(bldgs.size()) - 1;
  }
  void addFront(int parcel, int street, char side, int sideLine, int fa, int fb, int clLine, bool hAxis, double ord,
                int district) {
    Front fr;
    fr.key = static_cast<uint64_t>(street) * 2 + (side == 'R' ? 1 : 0);
    fr.ord = ord;
    fr.parcel = parcel;
    fr.sideLine = sideLine;
    fr.fa = fa;
    fr.fb = fb;
    fr.clLine = clLine;
    fr.hAxis = hAxis;
    fr.district = district;
    fronts.push_back(fr);
  }

  void subdivide() {
    for (size_t bi = 0; bi < blocks.size(); ++bi) {
      Rng R(mix(seed, 0x424C4F43ULL, static_cast<uint64_t>(blocks[bi].band) * 1000003ULL + static_cast<uint64_t>(blocks[bi].k)));
      BCtx C;
      C.B = &blocks[bi];
      C.bi = static_cast<int>(bi);
      C.ring = blockRing(blocks[bi]);
      for (int c = 0; c < 4; ++c)
        if (blocks[bi].r[c] > 0) C.avoid.push_back(blocks[bi].arcBox[c]);
      if (blocks[bi].park)
        buildPark(C, R);
      else
        buildResidential(C, R);
    }
  }
  void buildPark(BCtx& C, Rng& R) {
    BlockL& B = *C.B;
    const double Lb = B.xr0 - B.xl0, Lt = B.xr1 - B.xl1;
    const int ns = std::min(Lb, Lt) >= 120 ? 2 : 1;
    std::vector<int> PB, PT, PS;
    std::vector<double> fr;
    for (int k = 1; k <= ns; ++k) fr.push_back(static_cast<double>(k) / (ns + 1) + R.uni(-0.08, 0.08));
    for (double u : fr) {
      PB.push_back(onLineX(B.Lb, B.xl0 + u * Lb));
      PT.push_back(onLineX(B.Lt, B.xl1 + u * Lt));
      PS.push_back(newLine(PB.back(), PT.back()));
    }
    const double ym = (B.y0 + B.y1) / 2;
    for (int k = 0; k <= ns; ++k) {
      std::vector<Piece> r;
      double xa, xb;
      if (k == 0) {
        mvC(r, C, -1, PT[0], PB[0]);
        r.push_back(Piece{PS[0], PB[0], PT[0]});
        xa = B.xl(ym);
      } else {
        const int a = k - 1;
        if (k == ns) {
          mvC(r, C, -1, PB[static_cast<size_t>(a)], PT[static_cast<size_t>(a)]);
        } else {
          mvC(r, C, -1, PB[static_cast<size_t>(a)], PB[static_cast<size_t>(k)]);
          r.push_back(Piece{PS[static_cast<size_t>(k)], PB[static_cast<size_t>(k)], PT[static_cast<size_t>(k)]});
          mvC(r, C, -1, PT[static_cast<size_t>(k)], PT[static_cast<size_t>(a)]);
        }
        r.push_back(Piece{PS[static_cast<size_t>(a)], PT[static_cast<size_t>(a)], PB[static_cast<size_t>(a)]});
        xa = B.xl0 + fr[static_cast<size_t>(a)] * Lb + (B.xl1 + fr[static_cast<size_t>(a)] * Lt - B.xl0 - fr[static_cast<size_t>(a)] * Lb) * 0.5;
      }
      if (k == ns)
        xb = B.xr(ym);
      else
        xb = B.xl0 + fr[static_cast<size_t>(k)] * Lb + (B.xl1 + fr[static_cast<size_t>(k)] * Lt - B.xl0 - fr[static_cast<size_t>(k)] * Lb) * 0.5;
      addParcel(C_PARK, (xa + xb) / 2, ym, C.bi, &r);
    }
  }

  void buildResidential(BCtx& C, Rng& R) {
    BlockL& B = *C.B;
    const Style& st = kStyles[distStyle[static_cast<size_t>(B.district)]];
    C.st = &st;
    const double D = B.y1 - B.y0;
    const double Lmn = std::min(B.xr0 - B.xl0, B.xr1 - B.xl1);
    const BandL& Bd = bands[static_cast<size_t>(B.band)];
    // ---- heads: a strip of parcels fronting the north-south street
    C.hL = Lmn >= 90 && R.chance(0.28);
    C.hR = Lmn >= (C.hL ? 125 : 90) && R.chance(0.28);
    for (int side = 0; side < 2; ++side) {
      const bool on = side == 0 ? C.hL : C.hR;
      if (!on) continue;
      const double E = R.uni(12, std::min(22.0, 0.45 * Lmn - 20));
      int hb, ht, HLn;
      if (side == 0) {
        hb = onLineX(B.Lb, B.xl0 + E);
        ht = onLineX(B.Lt, B.xl1 + E);
        HLn = newLine(hb, ht);
        C.EL = E;
        C.HL = HLn;
        C.HLb = hb;
        C.HLt = ht;
      } else {
        hb = onLineX(B.Lb, B.xr0 - E);
        ht = onLineX(B.Lt, B.xr1 - E);
        HLn = newLine(hb, ht);
        C.ER = E;
        C.HR = HLn;
        C.HRb = hb;
        C.HRt = ht;
      }
      C.paths.push_back(linePath(HLn));
      const int pidx = static_cast<int>(C.paths.size()) - 1;
      (side == 0 ? C.pHL : C.pHR) = pidx;
      const int sideLine = side == 0 ? B.Ll : B.Lr;
      const double yTb = vx[static_cast<size_t>(side == 0 ? B.Pl0 : B.Pr0)].y;
      const double yTt = vx[static_cast<size_t>(side == 0 ? B.Pl1 : B.Pr1)].y;
      std::vector<double> w;
      int dummy;
      frontages(R, D, std::max(8.0, yTb - B.y0 + 5.5), std::max(8.0, B.y1 - yTt + 5.5), st, false, w, dummy);
      std::vector<double> ys;
      double y = B.y0;
      for (size_t i = 0; i + 1 < w.size(); ++i) ys.push_back(y += w[i]);
      std::vector<int> SS, SH, SL;  // side vertex, head-line vertex, split line
      for (double yy : ys) {
        const int a = onLineY(sideLine, yy), h = onLineY(HLn, yy);
        SS.push_back(a);
        SH.push_back(h);
        SL.push_back(side == 0 ? newLine(a, h) : newLine(h, a));
        (side == 0 ? C.hlAvoid : C.hrAvoid).push_back(yy);
      }
      const VSt& vs = Bd.st[static_cast<size_t>(B.k + side)];
      const int n = static_cast<int>(ys.size());
      for (int i = 0; i <= n; ++i) {
        std::vector<Piece> r;
        const int lo = i == 0 ? -1 : i - 1, hi = i == n ? -1 : i;
        const size_t ulo = static_cast<size_t>(lo), uhi = static_cast<size_t>(hi);
        if (side == 0) {
          if (lo < 0) {
            mvC(r, C, -1, SS[uhi], hb);
            mvC(r, C, pidx, hb, SH[uhi]);
            r.push_back(Piece{SL[uhi], SH[uhi], SS[uhi]});
          } else if (hi < 0) {
            mvC(r, C, -1, ht, SS[ulo]);
            r.push_back(Piece{SL[ulo], SS[ulo], SH[ulo]});
            mvC(r, C, pidx, SH[ulo], ht);
          } else {
            mvC(r, C, -1, SS[uhi], SS[ulo]);
            r.push_back(Piece{SL[ulo], SS[ulo], SH[ulo]});
            mvC(r, C, pidx, SH[ulo], SH[uhi]);
            r.push_back(Piece{SL[uhi], SH[uhi], SS[uhi]});
          }
        } else {
          if (lo < 0) {
            mvC(r, C, -1, hb, SS[uhi]);
            r.push_back(Piece{SL[uhi], SS[uhi], SH[uhi]});
            mvC(r, C, pidx, SH[uhi], hb);
          } else if (hi < 0) {
            mvC(r, C, -1, SS[ulo], ht);
            mvC(r, C, pidx, ht, SH[ulo]);
            r.push_back(Piece{SL[ulo], SH[ulo], SS[ulo]});
          } else {
            mvC(r, C, -1, SS[ulo], SS[uhi]);
            r.push_back(Piece{SL[uhi], SS[uhi], SH[uhi]});
            mvC(r, C, pidx, SH[uhi], SH[ulo]);
            r.push_back(Piece{SL[ulo], SH[ulo], SS[ulo]});
          }
        }
        const double ya = lo < 0 ? B.y0 : ys[ulo], yb = hi < 0 ? B.y1 : ys[uhi];
        const int p = addParcel(C_BUILT, 0, 0, C.bi, &r);
        // building: front on the side street, depth towards the head line
        const double sf = R.uni(0.7, std::max(0.8, std::min(st.sfmax, 3.0)));
        const double gap = std::min(R.uni(st.gapmin, st.gapmax) * 0.5, std::max(0.0, (yb - ya - 1.4 - 4.0) / 2));
        Box b;
        if (side == 0) {
          b.x0 = std::max(B.xl(ya), B.xl(yb)) + sf;
          const double lim = std::min(B.xl(ya), B.xl(yb)) + E - 0.7;
          b.x1 = std::min(lim, b.x0 + R.uni(st.bdmin, st.bdmax));
        } else {
          b.x1 = std::min(B.xr(ya), B.xr(yb)) - sf;
          const double lim = std::max(B.xr(ya), B.xr(yb)) - E + 0.7;
          b.x0 = std::max(lim, b.x1 - R.uni(st.bdmin, st.bdmax));
        }
        b.y0 = ya + 0.7 + gap;
        b.y1 = yb - 0.7 - gap;
        const int fa = lo < 0 ? (side == 0 ? B.Pl0 : B.Pr0) : SS[ulo];
        const int fb = hi < 0 ? (side == 0 ? B.Pl1 : B.Pr1) : SS[uhi];
        if (fitRect(b, C.avoid, 4.0, 3.0)) {
          addBldg(b, p);
        } else {
          ++failedBldg;
          Parcel& pp = parcels[static_cast<size_t>(p)];
          pp.culture = C_GARDEN;
          pp.px = side == 0 ? std::max(B.xl(ya), B.xl(yb)) + E / 2 : std::min(B.xr(ya), B.xr(yb)) - E / 2;
          pp.py = (ya + yb) / 2;
        }
        addFront(p, vs.street, side == 0 ? 'R' : 'L', sideLine, fa, fb, vs.clLine, false, (ya + yb) / 2, B.district);
      }
    }
    // ---- left / right boundaries of the rows
    Div LB, RB;
    LB.path = C.hL ? C.pHL : -1;
    LB.ln = {C.hL ? C.HL : B.Ll};
    LB.xf = B.xl0 + (C.hL ? C.EL : 0);
    LB.yf = B.y0;
    LB.xb = B.xl1 + (C.hL ? C.EL : 0);
    LB.yb = B.y1;
    RB.path = C.hR ? C.pHR : -1;
    RB.ln = {C.hR ? C.HR : B.Lr};
    RB.xf = B.xr0 - (C.hR ? C.ER : 0);
    RB.yf = B.y0;
    RB.xb = B.xr1 - (C.hR ? C.ER : 0);
    RB.yb = B.y1;
    // ---- back line(s)
    const double rowLen = std::min(RB.xAt(B.y0) - LB.xAt(B.y0), RB.xAt(B.y1) - LB.xAt(B.y1));
    C.dbl = D >= 70 && R.chance(0.18);
    const double minRow = std::max(16.0, 0.38 * D);
    auto mkBack = [&](Back& k, double yl, double yr, bool kink) {
      yl = avoidVal(yl, C.hlAvoid, 1.5, B.y0 + 15, B.y1 - 15);
      yr = avoidVal(yr, C.hrAvoid, 1.5, B.y0 + 15, B.y1 - 15);
      k.vl = onLineY(LB.ln[0], yl);
      k.vr = onLineY(RB.ln[0], yr);
      const P2 pl = vx[static_cast<size_t>(k.vl)], pr = vx[static_cast<size_t>(k.vr)];
      k.pts = {pl};
      Path p;
      if (kink) {
        const double xk = pl.x + (pr.x - pl.x) * R.uni(0.35, 0.65);
        double yk = pl.y + (pr.y - pl.y) * (xk - pl.x) / (pr.x - pl.x) + R.uni(2, 5) * (R.chance(0.5) ? 1 : -1);
        yk = std::max(B.y0 + minRow, std::min(B.y1 - minRow, yk));
        const int vk = newV(xk, yk);
        k.pts.push_back(P2{xk, yk});
        k.pv = {k.vl, vk, k.vr};
        k.ln = {newLine(k.vl, vk), newLine(vk, k.vr)};
        pathAdd(p, k.ln[0], k.vl, vk);
        pathAdd(p, k.ln[1], vk, k.vr);
      } else {
        k.pv = {k.vl, k.vr};
        k.ln = {newLine(k.vl, k.vr)};
        pathAdd(p, k.ln[0], k.vl, k.vr);
      }
      k.pts.push_back(pr);
      C.paths.push_back(p);
      k.path = static_cast<int>(C.paths.size()) - 1;
    };
    const double slantMax = std::min(0.1 * D, 0.08 * rowLen);
    if (C.dbl) {
      const double ws = R.uni(6, std::min(20.0, D - 2 * 24));
      const double ys = B.y0 + (D - ws) / 2 + R.uni(-2, 2);
      mkBack(C.bks, ys, ys, false);
      mkBack(C.bkn, ys + ws, ys + ws, false);
    } else {
      const double yl = B.y0 + D * R.uni(0.44, 0.56);
      double yr = yl;
      if (R.chance(0.3)) yr = yl + R.uni(-slantMax, slantMax);
      yr = std::max(B.y0 + minRow, std::min(B.y1 - minRow, yr));
      mkBack(C.bks, std::max(B.y0 + minRow, std::min(B.y1 - minRow, yl)), yr, R.chance(0.15) && rowLen > 60);
      C.bkn = C.bks;
    }
    // ---- rows
    buildRow(C, R, LB, RB, false);
    buildRow(C, R, LB, RB, true);
    // ---- interior garden strip between the two back lines
    if (C.dbl) {
      const double xa = std::max(vx[static_cast<size_t>(C.bks.vl)].x, vx[static_cast<size_t>(C.bkn.vl)].x);
      const double xz = std::min(vx[static_cast<size_t>(C.bks.vr)].x, vx[static_cast<size_t>(C.bkn.vr)].x);
      const int n = std::max(1, static_cast<int>((xz - xa) / R.uni(45, 90)));
      std::vector<int> GB = {C.bks.vl}, GT = {C.bkn.vl}, GL = {-1};
      std::vector<double> gx = {xa};
      std::vector<double> used = C.backS;
      used.insert(used.end(), C.backN.begin(), C.backN.end());
      for (int k = 1; k < n; ++k) {
        double x = xa + (xz - xa) * k / n + R.uni(-4, 4);
        x = avoidVal(x, used, 1.2, xa + 10, xz - 10);
        GB.push_back(regBack(C.bks, x));
        GT.push_back(regBack(C.bkn, x));
        GL.push_back(newLine(GB.back(), GT.back()));
        gx.push_back(x);
      }
      GB.push_back(C.bks.vr);
      GT.push_back(C.bkn.vr);
      GL.push_back(-1);
      gx.push_back(xz);
      for (int k = 0; k < n; ++k) {
        std::vector<Piece> r;
        mvC(r, C, C.bks.path, GB[static_cast<size_t>(k)], GB[static_cast<size_t>(k) + 1]);
        if (k + 1 == n)
          mvC(r, C, RB.path, GB[static_cast<size_t>(k) + 1], GT[static_cast<size_t>(k) + 1]);
        else
          r.push_back(Piece{GL[static_cast<size_t>(k) + 1], GB[static_cast<size_t>(k) + 1], GT[static_cast<size_t>(k) + 1]});
        mvC(r, C, C.bkn.path, GT[static_cast<size_t>(k) + 1], GT[static_cast<size_t>(k)]);
        if (k == 0)
          mvC(r, C, LB.path, GT[0], GB[0]);
        else
          r.push_back(Piece{GL[static_cast<size_t>(k)], GT[static_cast<size_t>(k)], GB[static_cast<size_t>(k)]});
        const double xm = (gx[static_cast<size_t>(k)] + gx[static_cast<size_t>(k) + 1]) / 2;
        addParcel(C_GARDEN, xm, (C.bks.yAt(xm) + C.bkn.yAt(xm)) / 2, C.bi, &r);
      }
    }
  }

  void buildRow(BCtx& C, Rng& R, const Div& LB0, const Div& RB0, bool north) {
    BlockL& B = *C.B;
    const Style& st = *C.st;
    const double sg = north ? -1.0 : 1.0;
    const double yF = north ? B.y1 : B.y0;
    const Back& K = north ? C.bkn : C.bks;
    const int side = north ? B.Lt : B.Lb;
    Div LB = LB0, RB = RB0;
    LB.front = north ? (C.hL ? C.HLt : B.Pt0) : (C.hL ? C.HLb : B.Pb0);
    RB.front = north ? (C.hR ? C.HRt : B.Pt1) : (C.hR ? C.HRb : B.Pb1);
    LB.back = K.vl;
    RB.back = K.vr;
    const double yBl = vx[static_cast<size_t>(K.vl)].y, yBr = vx[static_cast<size_t>(K.vr)].y;
    const double xaEff = std::max(LB.xAt(yF), LB.xAt(yBl));
    const double xzEff = std::min(RB.xAt(yF), RB.xAt(yBr));
    double w0min = 0, wlmin = 0;
    if (!C.hL) w0min = std::max(8.0, vx[static_cast<size_t>(LB.front)].x - xaEff + 4.5);
    if (!C.hR) wlmin = std::max(8.0, xzEff - vx[static_cast<size_t>(RB.front)].x + 4.5);
    std::vector<double> w;
    int apt = -1;
    frontages(R, xzEff - xaEff, w0min, wlmin, st, xzEff - xaEff >= 50, w, apt);
    const int n = static_cast<int>(w.size());
    std::vector<Div> dv(static_cast<size_t>(n) + 1);
    dv[0] = LB;
    dv[static_cast<size_t>(n)] = RB;
    std::vector<double>& used = north ? C.backN : C.backS;
    std::vector<double> avoidX = {vx[static_cast<size_t>(K.vl)].x, vx[static_cast<size_t>(K.vr)].x};
    for (size_t k = 1; k + 1 < K.pts.size(); ++k) avoidX.push_back(K.pts[k].x);
    const std::vector<double>* other = (!C.dbl && north) ? &C.backS : nullptr;
    double x = xaEff;
    for (int i = 1; i < n; ++i) {
      x += w[static_cast<size_t>(i) - 1];
      Div d;
      d.xf = x;
      d.yf = yF;
      const double wl = w[static_cast<size_t>(i) - 1], wr = w[static_cast<size_t>(i)];
      int kind = 0;
      double off = 0;
      if (wl >= 8 && wr >= 8 && R.chance(0.08)) {
        kind = 1;
        off = R.uni(1.0, 2.2) * (R.chance(0.5) ? 1 : -1);
      } else if (wl >= 7 && wr >= 7 && R.chance(0.2)) {
        off = R.uni(-1.5, 1.5);
      }
      auto bad = [&](double xb) { return nearAny(xb, avoidX, 1.5) || (other && nearAny(xb, *other, 1.2)); };
      if (bad(x + off)) {
        const double lim = std::max(0.0, std::min(wl, wr) - 4.6);
        const double cands[] = {0, 1.3, -1.3, 0.65, -0.65, 1.95, -1.95, 2.6, -2.6};
        bool ok = false;
        for (double c : cands)
          if (std::fabs(c) <= lim && !bad(x + c)) {
            off = c;
            ok = true;
            break;
          }
        if (!ok) {
          // snap onto the conflicting vertex (the kink or the other row's
          // back point): that vertex simply becomes a node of degree 4
          double bestV = x, bestD = 1e300;
          for (size_t k = 2; k < avoidX.size(); ++k)
            if (std::fabs(avoidX[k] - x) < bestD) bestD = std::fabs((bestV = avoidX[k]) - x);
          if (other)
            for (double v : *other)
              if (std::fabs(v - x) < bestD) bestD = std::fabs((bestV = v) - x);
          off = bestV - x;
          kind = 0;
        }
        if (kind == 1 && std::fabs(off) < 0.9) kind = 0;
      }
      d.xb = x + off;
      d.front = onLineX(side, x);
      d.back = regBack(K, d.xb);
      d.yb = vx[static_cast<size_t>(d.back)].y;
      d.kind = kind;
      Path p;
      if (kind == 1) {
        const double jd = R.uni(0.25, 0.5) * sg * (d.yb - yF);
        d.jy = yF + sg * jd;
        const int j1 = newV(x, d.jy), j2 = newV(d.xb, d.jy);
        const int l1 = newLine(d.front, j1), l2 = newLine(j1, j2), l3 = newLine(j2, d.back);
        pathAdd(p, l1, d.front, j1);
        pathAdd(p, l2, j1, j2);
        pathAdd(p, l3, j2, d.back);
        d.ln = {l1, l3};
      } else {
        const int l = newLine(d.front, d.back);
        pathAdd(p, l, d.front, d.back);
        d.ln = {l};
      }
      C.paths.push_back(p);
      d.path = static_cast<int>(C.paths.size()) - 1;
      used.push_back(d.xb);
      dv[static_cast<size_t>(i)] = d;
    }
    const Strip& S = strips[static_cast<size_t>(north ? gaps[static_cast<size_t>(B.band) + 1].stripS
                                                      : gaps[static_cast<size_t>(B.band)].stripN)];
    const char sideCh = north ? 'R' : 'L';
    for (int j = 0; j < n; ++j) {
      Div& L = dv[static_cast<size_t>(j)];
      Div& Rr = dv[static_cast<size_t>(j) + 1];
      bool isApt = j == apt;
      const P2 bl = vx[static_cast<size_t>(L.back)], br = vx[static_cast<size_t>(Rr.back)];
      double dmin = std::min(sg * (bl.y - yF), sg * (br.y - yF));
      for (size_t k = 1; k + 1 < K.pts.size(); ++k)
        if (K.pts[k].x > bl.x && K.pts[k].x < br.x) dmin = std::min(dmin, sg * (K.pts[k].y - yF));
      double sf = R.uni(st.sfmin, st.sfmax);
      double bd = isApt ? R.uni(12, 18) : R.uni(st.bdmin, st.bdmax);
      if (sf + bd > dmin - 0.7) {
        bd = dmin - 0.7 - sf;
        if (bd < 7) {
          sf = 0.7;
          bd = std::min(isApt ? 18.0 : st.bdmax, dmin - 1.4);
        }
      }
      if (isApt && bd < 10) isApt = false;
      // optional back garden: a separate parcel behind the house
      double ys = 0;
      bool garden = false;
      if (!isApt && R.chance(st.pGarden)) {
        double lo = sf + bd + 1.5;
        const double hi = dmin - 4;
        if (L.kind == 1) lo = std::max(lo, sg * (L.jy - yF) + 1.5);
        if (Rr.kind == 1) lo = std::max(lo, sg * (Rr.jy - yF) + 1.5);
        if (hi > lo + 0.5) {
          std::vector<double> av;
          if (L.splitY > -1e8) av.push_back(L.splitY);
          if (j == 0) av.insert(av.end(), C.hlAvoid.begin(), C.hlAvoid.end());
          if (j == n - 1) av.insert(av.end(), C.hrAvoid.begin(), C.hrAvoid.end());
          double ylo = yF + sg * lo, yhi = yF + sg * hi;
          if (ylo > yhi) std::swap(ylo, yhi);
          ys = avoidVal(yF + sg * R.uni(lo, hi), av, 1.5, ylo, yhi);
          garden = !nearAny(ys, av, 1.5);
        }
      }
      const int Fl = L.front, Fr = Rr.front;
      std::vector<Piece> r, rr;
      int SLv = -1, SRv = -1;
      if (!garden) {
        if (!north) {
          mvC(r, C, -1, Fl, Fr);
          mvC(r, C, Rr.path, Fr, Rr.back);
          mvC(r, C, K.path, Rr.back, L.back);
          mvC(r, C, L.path, L.back, Fl);
        } else {
          mvC(r, C, -1, Fr, Fl);
          mvC(r, C, L.path, Fl, L.back);
          mvC(r, C, K.path, L.back, Rr.back);
          mvC(r, C, Rr.path, Rr.back, Fr);
        }
      } else {
        SLv = regDiv(L, ys);
        SRv = regDiv(Rr, ys);
        L.splitY = ys;
        Rr.splitY = ys;
        const int G = newLine(SLv, SRv);
        if (!north) {
          mvC(r, C, -1, Fl, Fr);
          mvC(r, C, Rr.path, Fr, SRv);
          r.push_back(Piece{G, SRv, SLv});
          mvC(r, C, L.path, SLv, Fl);
          rr.push_back(Piece{G, SLv, SRv});
          mvC(rr, C, Rr.path, SRv, Rr.back);
          mvC(rr, C, K.path, Rr.back, L.back);
          mvC(rr, C, L.path, L.back, SLv);
        } else {
          mvC(r, C, -1, Fr, Fl);
          mvC(r, C, L.path, Fl, SLv);
          r.push_back(Piece{G, SLv, SRv});
          mvC(r, C, Rr.path, SRv, Fr);
          rr.push_back(Piece{G, SRv, SLv});
          mvC(rr, C, L.path, SLv, L.back);
          mvC(rr, C, K.path, L.back, Rr.back);
          mvC(rr, C, Rr.path, Rr.back, SRv);
        }
      }
      const int p = addParcel(C_BUILT, 0, 0, C.bi, &r);
      // building
      Box b;
      auto mkBox = [&](double sf1, double bd1) {
        double ya = yF + sg * sf1, yb = yF + sg * (sf1 + bd1);
        if (ya > yb) std::swap(ya, yb);
        double lmn, lmx, rmn, rmx;
        L.xRange(ya - 0.7, yb + 0.7, lmn, lmx);
        Rr.xRange(ya - 0.7, yb + 0.7, rmn, rmx);
        b = Box{lmx + 0.7, ya, rmn - 0.7, yb};
      };
      mkBox(sf, bd);
      if (isApt) {
        b.x0 += R.uni(0, 1.5);
        b.x1 -= R.uni(0, 1.5);
      } else if (st.gapmax > 0) {
        const double avail = b.x1 - b.x0;
        const double room = std::max(0.0, avail - std::max(3.5, 0.55 * avail));
        double g1 = R.uni(st.gapmin, st.gapmax), g2 = R.uni(st.gapmin, st.gapmax);
        if (g1 + g2 > room) {
          const double k = room / (g1 + g2);
          g1 *= k;
          g2 *= k;
        }
        b.x0 += g1;
        b.x1 -= g2;
      }
      bool okB = fitRect(b, C.avoid, isApt ? 10.0 : 3.0, isApt ? 8.0 : 4.0);
      if (!okB && (j == 0 || j == n - 1)) {
        // corner parcel at a rounded corner: set the house back behind the arc
        double dep = 0;
        for (const Box& a : C.avoid) {
          if (north ? a.y1 < yF - 1 : a.y0 > yF + 1) continue;  // a corner of the other row
          dep = std::max(dep, north ? yF - a.y0 : a.y1 - yF);
        }
        const double sf2 = dep + 0.1, bd2 = std::min(bd, dmin - 0.7 - sf2);
        if (bd2 >= 5) {
          mkBox(sf2, bd2);
          okB = fitRect(b, C.avoid, isApt ? 10.0 : 3.0, isApt ? 8.0 : 4.0);
        }
      }
      if (okB) {
        addBldg(b, p);
        if (isApt) parcels[static_cast<size_t>(p)].apt = static_cast<uint8_t>(2 + (w[static_cast<size_t>(j)] > 24) + (w[static_cast<size_t>(j)] > 29));
      } else {
        ++failedBldg;
        Parcel& pp = parcels[static_cast<size_t>(p)];
        pp.culture = C_GARDEN;
        const double yl = yF + sg * (garden ? sg * (ys - yF) : dmin) / 2;
        pp.px = (L.xAt(yl) + Rr.xAt(yl)) / 2;
        pp.py = yl;
      }
      if (garden) {
        const double yl = (ys + yF + sg * dmin) / 2;
        addParcel(C_GARDEN, (L.xAt(yl) + Rr.xAt(yl)) / 2, yl, C.bi, &rr);
      }
      // --messy: room for a gap or sliver carved out of this parcel along its
      // right division line, behind the house (either side of a garden split)
      if (messy && okB && j >= 1 && j + 1 < n && Rr.kind == 0 && Rr.ln.size() == 1) {
        double a0 = sg * ((sg > 0 ? b.y1 : b.y0) - yF) + 1.3, a1 = dmin - 3.5;
        if (garden) {
          const double sy = sg * (ys - yF);
          if (sy - 1.0 - a0 < a1 - sy - 1.0)
            a0 = sy + 1.0;
          else
            a1 = sy - 1.0;
        }
        if (a1 - a0 >= 5) {
          double ya = yF + sg * a0, yb = yF + sg * a1;
          if (ya > yb) std::swap(ya, yb);
          double lmn, lmx, rmn, rmx;
          L.xRange(ya, yb, lmn, lmx);
          Rr.xRange(ya, yb, rmn, rmx);
          const double dmax = std::min(2.5, (rmn - lmx - 1.6) / 2);
          if (dmax >= 0.6) gapCands.push_back(GapCand{Rr.ln[0], ya, yb, dmax});
        }
      }
      const double xm = (vx[static_cast<size_t>(Fl)].x + vx[static_cast<size_t>(Fr)].x) / 2;
      const size_t ji = static_cast<size_t>(std::upper_bound(S.jx.begin(), S.jx.end(), xm) - S.jx.begin()) - 1;
      addFront(p, S.segAfter[ji], sideCh, side, Fl, Fr, S.clLine, true, xm, B.district);
    }
  }

  // ================================================== road parcels
  bool placeCut(RSeg& s, Rng& R) {
    if (s.kind == RS_BRS || s.kind == RS_BRN) {
      newLine(s.va, s.vb);
      s.cut = true;
      s.cutPos = vx[static_cast<size_t>(s.va)].y;
      return true;
    }
    const double span = s.fhi - s.flo;
    const double c0 = R.uni(s.flo, s.fhi);
    for (double clr : {1.0, 0.6}) {
      for (int k = 0; k <= static_cast<int>(span / 0.25) + 2; ++k) {
        const double c = c0 + ((k & 1) ? 1 : -1) * 0.25 * ((k + 1) / 2);
        if (c < s.flo || c > s.fhi) continue;
        const double ta = s.axis == 0 ? tOfX(s.lineA, c) : tOfY(s.lineA, c);
        const double tb = s.axis == 0 ? tOfX(s.lineB, c) : tOfY(s.lineB, c);
        if (!freeAt(s.lineA, ta, clr) || !freeAt(s.lineB, tb, clr)) continue;
        const int va = onLineT(s.lineA, ta), vb = onLineT(s.lineB, tb);
        newLine(va, vb);
        s.cut = true;
        s.cutPos = c;
        return true;
      }
    }
    return false;
  }
  void roadParcels() {
    Rng R(mix(seed, 0x524F4144ULL));
    const int nn = static_cast<int>(rnodes.size());
    std::vector<int> uf(static_cast<size_t>(nn));
    for (int i = 0; i < nn; ++i) uf[static_cast<size_t>(i)] = i;
    auto find = [&](int a) {
      while (uf[static_cast<size_t>(a)] != a) a = uf[static_cast<size_t>(a)] = uf[static_cast<size_t>(uf[static_cast<size_t>(a)])];
      return a;
    };
    for (auto& s : rsegs)
      if (!s.feasible) uf[static_cast<size_t>(find(s.n0))] = find(s.n1);
    std::vector<int> deg(static_cast<size_t>(nn) + 1, 0);
    for (auto& s : rsegs) {
      ++deg[static_cast<size_t>(s.n0) + 1];
      ++deg[static_cast<size_t>(s.n1) + 1];
    }
    for (int i = 0; i < nn; ++i) deg[static_cast<size_t>(i) + 1] += deg[static_cast<size_t>(i)];
    std::vector<int> adj(static_cast<size_t>(deg[static_cast<size_t>(nn)])), pos(deg.begin(), deg.end() - 1);
    for (size_t i = 0; i < rsegs.size(); ++i) {
      adj[static_cast<size_t>(pos[static_cast<size_t>(rsegs[i].n0)]++)] = static_cast<int>(i);
      adj[static_cast<size_t>(pos[static_cast<size_t>(rsegs[i].n1)]++)] = static_cast<int>(i);
    }
    std::vector<std::vector<int>> members(static_cast<size_t>(nn));
    for (int i = 0; i < nn; ++i) members[static_cast<size_t>(find(i))].push_back(i);
    std::vector<int> cl(static_cast<size_t>(nn), -1);  // per root
    int nc = 0;
    if (riverGap >= 0)  // the river's bridges are road parcels of their own: every river stretch gets nodes
      for (int bn : gaps[static_cast<size_t>(riverGap)].brNode)
        if (cl[static_cast<size_t>(find(bn))] < 0) cl[static_cast<size_t>(find(bn))] = nc++;
    auto grow = [&](int root, int target) {
      const int c = nc++;
      std::vector<int> q = {root};
      cl[static_cast<size_t>(root)] = c;
      int size = static_cast<int>(members[static_cast<size_t>(root)].size());
      for (size_t qi = 0; qi < q.size() && size < target; ++qi) {
        for (int m : members[static_cast<size_t>(q[qi])]) {
          for (int k = deg[static_cast<size_t>(m)]; k < deg[static_cast<size_t>(m) + 1] && size < target; ++k) {
            const RSeg& s = rsegs[static_cast<size_t>(adj[static_cast<size_t>(k)])];
            const int o = find(s.n0 == m ? s.n1 : s.n0);
            if (cl[static_cast<size_t>(o)] >= 0) continue;
            cl[static_cast<size_t>(o)] = c;
            size += static_cast<int>(members[static_cast<size_t>(o)].size());
            q.push_back(o);
          }
        }
      }
    };
    // one very large road parcel in the middle of the town (blocks become its holes)
    int best = -1;
    double bd = 1e300;
    for (int i = 0; i < nn; ++i) {
      const RNode& nd = rnodes[static_cast<size_t>(i)];
      if (nd.kind != RN_JUNC) continue;
      const double d = std::hypot(nd.x - W / 2, nd.y - H / 2);
      if (d < bd) {
        bd = d;
        best = i;
      }
    }
    grow(find(best), std::max(std::min(9, nn / 2), std::min(30, nn / 8)));
    static const int sizes[] = {1, 2, 2, 3, 3, 3, 4, 4, 5, 6, 8};
    for (int i = 0; i < nn; ++i) {
      const int r = find(i);
      if (cl[static_cast<size_t>(r)] < 0) grow(r, sizes[R.range(0, 10)]);
    }
    for (auto& s : rsegs) {
      if (cl[static_cast<size_t>(find(s.n0))] == cl[static_cast<size_t>(find(s.n1))]) continue;
      if (!placeCut(s, R)) die("no place for a road cut");
    }
    for (int i = 0; i < nn; ++i) rnodes[static_cast<size_t>(i)].cluster = cl[static_cast<size_t>(find(i))];
    // one road parcel per cluster, located at a junction (or bridge, or belt road end)
    std::vector<P2> pt(static_cast<size_t>(nc));
    std::vector<int> rank(static_cast<size_t>(nc), 9);
    for (int i = 0; i < nn; ++i) {
      const RNode& nd = rnodes[static_cast<size_t>(i)];
      const int rk = nd.kind == RN_JUNC ? 0 : (nd.kind == RN_BRIDGE ? 1 : 2);
      if (rk < rank[static_cast<size_t>(nd.cluster)]) {
        rank[static_cast<size_t>(nd.cluster)] = rk;
        pt[static_cast<size_t>(nd.cluster)] = P2{nd.x, nd.y};
      }
    }
    for (auto& s : rsegs) {
      if (!s.cut || (s.kind != RS_TH && s.kind != RS_TV)) continue;
      const int term = rnodes[static_cast<size_t>(s.n0)].kind == RN_TERM ? s.n0 : s.n1;
      const RNode& t = rnodes[static_cast<size_t>(term)];
      if (rank[static_cast<size_t>(t.cluster)] != 2) continue;
      if (s.kind == RS_TH)
        pt[static_cast<size_t>(t.cluster)] = P2{(t.x + s.cutPos) / 2, t.y};
      else
        pt[static_cast<size_t>(t.cluster)] = P2{t.x, (t.y + s.cutPos) / 2};
    }
    for (int c = 0; c < nc; ++c) addParcel(C_ROAD, pt[static_cast<size_t>(c)].x, pt[static_cast<size_t>(c)].y, -1, nullptr);
    nRoadParcels = nc;
  }

  // ================================================== fields and water
  // cut a belt piece [a,b] (along axis) into fields with cuts from line A to line B
  void fieldCuts(Rng& R, double a, double b, bool alongY, int lineA, const std::vector<Entry>* esB, int lineB0,
                 double cross) {
    const double len = b - a;
    const int n = std::max(1, static_cast<int>(std::lround(len / R.uni(80, 220))));
    std::vector<double> cuts;
    for (int k = 1; k < n; ++k) {
      const double base = a + len * k / n + R.uni(-0.15, 0.15) * len / n;
      bool done = false;
      for (int t = 0; t < 60 && !done; ++t) {
        const double c = base + ((t & 1) ? 1 : -1) * 0.5 * ((t + 1) / 2);
        if (c < a + 15 || c > b - 15) continue;
        int lb = lineB0;
        if (esB) {
          const Entry* e = findEntry(*esB, c);
          if (!e) continue;
          lb = e->line;
        }
        const double ta = alongY ? tOfY(lineA, c) : tOfX(lineA, c);
        const double tb = alongY ? tOfY(lb, c) : tOfX(lb, c);
        if (!freeAt(lineA, ta, 2.0) || !freeAt(lb, tb, 2.0)) continue;
        newLine(onLineT(lineA, ta), onLineT(lb, tb));
        cuts.push_back(c);
        done = true;
      }
    }
    std::vector<double> e = {a};
    e.insert(e.end(), cuts.begin(), cuts.end());
    e.push_back(b);
    for (size_t k = 0; k + 1 < e.size(); ++k) {
      const double m = (e[k] + e[k + 1]) / 2;
      if (alongY)
        addParcel(C_FIELD, cross, m, -1, nullptr);
      else
        addParcel(C_FIELD, m, cross, -1, nullptr);
    }
  }
  // Calls f(a, b) for every gap wider than 1 m in [lo, hi] between the
  // sorted intervals, in order.
  template <class F>
  static void forEachGap(const std::vector<std::pair<double, double>>& sorted, double lo, double hi, F f) {
    double a = lo;
    for (size_t k = 0; k <= sorted.size(); ++k) {
      const double b = k < sorted.size() ? sorted[k].first : hi;
      if (b > a + 1) f(a, b);
      if (k < sorted.size()) a = sorted[k].second;
    }
  }
  void fieldsAndWater() {
    Rng R(mix(seed, 0x4649454CULL));
    // left and right belts: pieces between main roads / canals
    std::vector<std::pair<double, double>> oy;
    for (auto& G : gaps) {
      if (G.main) oy.push_back({G.ylo, G.yhi});
      if (G.canal) oy.push_back({G.q1, G.q2});
    }
    std::sort(oy.begin(), oy.end());
    for (int side = 0; side < 2; ++side)
      forEachGap(oy, 0, H, [&](double a, double b) {
        if (side == 0)
          fieldCuts(R, a, b, true, Lol, &beltLE, -1, X0 / 2);
        else
          fieldCuts(R, a, b, true, Lor, &beltRE, -1, (X1 + W) / 2);
      });
    // bottom and top belts: pieces between main north-south roads
    for (int side = 0; side < 2; ++side) {
      std::vector<std::pair<double, double>> ox;
      for (auto& T : thr)
        if (T.main) {
          const double x = side == 0 ? T.x[0] : T.x[static_cast<size_t>(nb)];
          ox.push_back({x - T.w / 2, x + T.w / 2});
        }
      std::sort(ox.begin(), ox.end());
      forEachGap(ox, X0, X1, [&](double a, double b) {
        if (side == 0)
          fieldCuts(R, a, b, false, Lob, &urbB, -1, Y0 / 2);
        else
          fieldCuts(R, a, b, false, Lot, &urbT, -1, (Y1 + H) / 2);
      });
    }
    // canals: water parcels between the bridges, some cut once more
    for (size_t gi = 0; gi < gaps.size(); ++gi) {
      const GapL& G = gaps[gi];
      if (!G.canal || static_cast<int>(gi) == riverGap) continue;  // the river: no parcels
      const double ym = (G.q1 + G.q2) / 2;
      addParcel(C_WATER, X0 / 2, ym, -1, nullptr);
      addParcel(C_WATER, (X1 + W) / 2, ym, -1, nullptr);
      for (size_t i = 0; i < G.canalS.size(); ++i) {
        const double a = G.canalS[i].lo, b = G.canalS[i].hi;
        std::vector<double> e = {a};
        // a stretch with no node on its outline (bridges and quays all in one
        // road parcel) would be an isolated ring: cut it once in that case
        const bool nodeless = lines[static_cast<size_t>(G.canalS[i].line)].mid.empty() &&
                              lines[static_cast<size_t>(G.canalN[i].line)].mid.empty() &&
                              !rsegs[static_cast<size_t>(G.brS[i])].cut && !rsegs[static_cast<size_t>(G.brN[i])].cut &&
                              !rsegs[static_cast<size_t>(G.brS[i + 1])].cut && !rsegs[static_cast<size_t>(G.brN[i + 1])].cut;
        if (nodeless || (b - a > 150 && R.chance(0.5))) {
          for (int t = 0; t < 200; ++t) {
            const double c = R.uni(a + std::min(40.0, (b - a) / 4), b - std::min(40.0, (b - a) / 4));
            const int Ls = G.canalS[i].line, Ln = G.canalN[i].line;
            const double ts = tOfX(Ls, c), tn = tOfX(Ln, c);
            if (!freeAt(Ls, ts, 1.5) || !freeAt(Ln, tn, 1.5)) continue;
            newLine(onLineT(Ls, ts), onLineT(Ln, tn));
            e.push_back(c);
            break;
          }
        }
        e.push_back(b);
        for (size_t k = 0; k + 1 < e.size(); ++k) addParcel(C_WATER, (e[k] + e[k + 1]) / 2, ym, -1, nullptr);
      }
    }
  }

  // ================================================== --messy, --extent
  static RItem piece(int line, int from, int to) { return RItem{line, from, to, P2{0, 0}}; }
  static RItem point(P2 p) { return RItem{-1, -1, -1, p}; }
  int evAt(double x, double y) const {
    auto it = evMap.find(std::make_pair(x, y));
    if (it == evMap.end()) die("messy: vertex not found");
    return it->second;
  }
  // Gaps and slivers: a path P1-M1-M2-P2 beside a division line, inside the
  // parcel to its west, cuts a face without a parcel out of that parcel.  The
  // parcel's ring (truth, self check) keeps the division line, so a gap counts
  // to the truth polygon of the parcel it was carved from.
  void makeGaps() {
    const int C = static_cast<int>(gapCands.size());
    const int nG = std::max(2, static_cast<int>(std::lround(targetN / 2500.0)));
    const int nS = std::max(3, static_cast<int>(std::lround(targetN / 1500.0)));
    const int K = std::min(C, nG + nS);
    if (K <= 0) return;
    Rng R(mix(seed, 0x47415053ULL));
    std::vector<char> isGap(static_cast<size_t>(nG + nS), 0);
    for (int k = 0; k < nG; ++k) isGap[static_cast<size_t>(k)] = 1;
    for (int k = nG + nS - 1; k > 0; --k) std::swap(isGap[static_cast<size_t>(k)], isGap[static_cast<size_t>(R.range(0, k))]);
    for (int k = 0; k < K; ++k) {  // one candidate from each of K equal slices of the town
      int idx = static_cast<int>((k + R.u01()) * C / K);
      idx = std::max(0, std::min(C - 1, idx));
      const GapCand& c = gapCands[static_cast<size_t>(idx)];
      const bool gap = isGap[static_cast<size_t>(k)] && c.dmax >= 1.3;
      const double room = c.yb - c.ya;
      const double len = gap ? R.uni(3, std::min(7.0, room)) : R.uni(4, std::min(12.0, room));
      const double y1 = c.ya + R.uni(0, room - len), y2 = y1 + len;
      const double f1 = gap ? 0.25 : 0.12, f2 = gap ? 0.75 : 0.88;
      const double d1 = gap ? R.uni(1.2, c.dmax) : R.uni(0.3, std::min(0.8, c.dmax));
      const double d2 = gap ? R.uni(1.2, c.dmax) : R.uni(0.3, std::min(0.8, c.dmax));
      const P2 A = vx[static_cast<size_t>(lines[static_cast<size_t>(c.line)].a)];
      const P2 B = vx[static_cast<size_t>(lines[static_cast<size_t>(c.line)].b)];
      auto xOn = [&](double y) { return A.x + (B.x - A.x) * (y - A.y) / (B.y - A.y); };
      const int P1 = onLineY(c.line, y1), P2v = onLineY(c.line, y2);
      const double ym1 = y1 + f1 * len, ym2 = y1 + f2 * len;
      const int M1 = newV(xOn(ym1) - d1, ym1), M2 = newV(xOn(ym2) - d2, ym2);
      const int l1 = newLine(P1, M1), l2 = newLine(M1, M2), l3 = newLine(M2, P2v);
      Feat ft;
      ft.kind = gap ? F_GAP : F_SLIVER;
      ft.polys.push_back({Ring{piece(l1, P1, M1), piece(l2, M1, M2), piece(l3, M2, P2v), piece(c.line, P2v, P1)}});
      feats.push_back(ft);
      ++(gap ? nGaps : nSlivers);
    }
  }
  // The island: 2-5 parcels (garden / field, no postcode) in the south half of
  // the river's longest stretch between two bridges, a component of its own.
  Ring island;
  int islandStretch = -1;
  void makeIsland() {
    const GapL& G = gaps[static_cast<size_t>(riverGap)];
    int best = -1;
    for (size_t i = 0; i < G.canalS.size(); ++i)
      if (best < 0 || G.canalS[i].hi - G.canalS[i].lo > G.canalS[static_cast<size_t>(best)].hi - G.canalS[static_cast<size_t>(best)].lo)
        best = static_cast<int>(i);
    if (best < 0) return;
    Rng R(mix(seed, 0x49534C44ULL));
    const double a = G.canalS[static_cast<size_t>(best)].lo, b = G.canalS[static_cast<size_t>(best)].hi, Ls = b - a;
    double Li = std::min(160.0, std::max(35.0, Ls * R.uni(0.35, 0.6)));
    Li = std::min(Li, Ls - 16);
    if (Li < 24) return;
    const double xa = a + 8 + R.uni(0, Ls - 16 - Li), xb = xa + Li;
    const double ym = (G.q1 + G.q2) / 2, yl = G.q1 + R.uni(4, 6), yh = ym - R.uni(2, 3), h = yh - yl, yc = (yl + yh) / 2;
    const int k = std::max(2, std::min(5, static_cast<int>(Li / R.uni(18, 40))));
    std::vector<double> c(static_cast<size_t>(k) + 1);
    c[0] = xa;
    c[static_cast<size_t>(k)] = xb;
    for (int i = 1; i < k; ++i) c[static_cast<size_t>(i)] = xa + Li * (i + R.uni(-0.15, 0.15)) / k;
    // two x-monotone chains between the tips: bottom below yc - h/5, top above yc + h/5
    const int tl = newV(xa, yc + R.uni(-0.1, 0.1) * h), tr = newV(xb, yc + R.uni(-0.1, 0.1) * h);
    std::vector<int> bot = {tl}, top = {tl}, cb, ct;
    std::vector<double> mx;
    for (int i = 0; i < k; ++i) {
      const double x0 = c[static_cast<size_t>(i)], x1 = c[static_cast<size_t>(i) + 1];
      const double xm0 = x0 + (x1 - x0) * R.uni(0.35, 0.65), xm1 = x0 + (x1 - x0) * R.uni(0.35, 0.65);
      mx.push_back((xm0 + xm1) / 2);
      bot.push_back(newV(xm0, yl + R.uni(0, 0.3) * h));
      top.push_back(newV(xm1, yh - R.uni(0, 0.3) * h));
      if (i + 1 < k) {
        bot.push_back(newV(x1, yl + R.uni(0, 0.3) * h));
        top.push_back(newV(x1, yh - R.uni(0, 0.3) * h));
        cb.push_back(bot.back());
        ct.push_back(top.back());
      }
    }
    bot.push_back(tr);
    top.push_back(tr);
    island.clear();
    for (size_t i = 0; i + 1 < bot.size(); ++i) island.push_back(piece(newLine(bot[i], bot[i + 1]), bot[i], bot[i + 1]));
    std::vector<RItem> tp;
    for (size_t i = 0; i + 1 < top.size(); ++i) tp.push_back(piece(newLine(top[i], top[i + 1]), top[i + 1], top[i]));
    island.insert(island.end(), tp.rbegin(), tp.rend());
    for (size_t i = 0; i < cb.size(); ++i) newLine(cb[i], ct[i]);
    for (int i = 0; i < k; ++i) {
      double x = (c[static_cast<size_t>(i)] + c[static_cast<size_t>(i) + 1]) / 2;
      if (i == 0) x = (std::min(mx[0], c[1]) + c[1]) / 2;
      if (i == k - 1) x = (c[static_cast<size_t>(k) - 1] + std::max(mx[static_cast<size_t>(k) - 1], c[static_cast<size_t>(k) - 1])) / 2;
      addParcel(R.chance(0.5) ? C_GARDEN : C_FIELD, x, yc, -1, nullptr);
      ++islandParcels;
    }
    islandStretch = best;
    Feat ft;
    ft.kind = F_ISLAND;
    ft.polys.push_back({island});
    feats.push_back(ft);
  }
  // The extent: an irregular polygon 15-75 m around the outline [0,W]x[0,H],
  // four x- or y-monotone chains (one per side, each in its own half-plane),
  // so it is simple.  With a river it has vertices on both banks' lines.
  void makeExtent() {
    Rng R(mix(seed, 0x4558544EULL));
    double m = R.uni(20, 50);
    auto step = [&]() {  // a random walk pulled towards 40 m
      m = std::max(15.0, std::min(75.0, m + 0.25 * (40 - m) + R.uni(-15, 15)));
      return m;
    };
    const double q1 = riverGap >= 0 ? gaps[static_cast<size_t>(riverGap)].q1 : -1;
    const double q2 = riverGap >= 0 ? gaps[static_cast<size_t>(riverGap)].q2 : -1;
    auto samples = [&](double len, bool banks) {
      std::vector<double> v;
      for (double t = R.uni(10, 40); t < len - 10; t += R.uni(25, 80))
        if (!banks || t < q1 - 8 || t > q2 + 8) v.push_back(t);
      if (banks) {
        v.push_back(q1);
        v.push_back(q2);
        std::sort(v.begin(), v.end());
      }
      return v;
    };
    const bool banks = riverGap >= 0;
    ext.clear();
    ext.push_back(P2{-step(), -step()});
    for (double x : samples(W, false)) ext.push_back(P2{x, -step()});
    ext.push_back(P2{W + step(), -step()});
    for (double y : samples(H, banks)) {
      if (banks && y == q1) iR1 = static_cast<int>(ext.size());
      if (banks && y == q2) iR2 = static_cast<int>(ext.size());
      ext.push_back(P2{W + step(), y});
    }
    ext.push_back(P2{W + step(), H + step()});
    {
      std::vector<double> v = samples(W, false);
      for (auto it = v.rbegin(); it != v.rend(); ++it) ext.push_back(P2{*it, H + step()});
    }
    ext.push_back(P2{-step(), H + step()});
    {
      std::vector<double> v = samples(H, banks);
      for (auto it = v.rbegin(); it != v.rend(); ++it) {
        if (banks && *it == q2) iL2 = static_cast<int>(ext.size());
        if (banks && *it == q1) iL1 = static_cast<int>(ext.size());
        ext.push_back(P2{-step(), *it});
      }
    }
    Ring extR;
    auto extRun = [&](Ring& r, int i0, int i1) {  // ext[i0..i1], counter-clockwise, wrapping
      const int n = static_cast<int>(ext.size());
      for (int i = i0;; i = (i + 1) % n) {
        r.push_back(point(ext[static_cast<size_t>(i)]));
        if (i == i1) break;
      }
    };
    Feat mg;
    mg.kind = F_MARGIN;
    if (!banks) {
      extRun(extR, 0, static_cast<int>(ext.size()) - 1);
      mg.polys.push_back({extR, Ring{piece(Lob, cor[0], cor[1]), piece(Lor, cor[1], cor[2]), piece(Lot, cor[2], cor[3]),
                                     piece(Lol, cor[3], cor[0])}});
      feats.push_back(mg);
      return;
    }
    const int w1 = evAt(0, q1), w2 = evAt(0, q2), e1 = evAt(W, q1), e2 = evAt(W, q2);
    Ring south, north;
    extRun(south, iL1, iR1);
    south.push_back(piece(Lor, e1, cor[1]));
    south.push_back(piece(Lob, cor[1], cor[0]));
    south.push_back(piece(Lol, cor[0], w1));
    extRun(north, iR2, iL2);
    north.push_back(piece(Lol, w2, cor[3]));
    north.push_back(piece(Lot, cor[3], cor[2]));
    north.push_back(piece(Lor, cor[2], e2));
    mg.polys.push_back({south});
    mg.polys.push_back({north});
    feats.push_back(mg);
  }
  // The river: the canal gap without water parcels, its mouths open to the
  // margin (the outline is not an edge there), split by the bridges.
  void makeRiver() {
    const GapL& G = gaps[static_cast<size_t>(riverGap)];
    riverW = G.wc;
    const int w1 = evAt(0, G.q1), w2 = evAt(0, G.q2), e1 = evAt(W, G.q1), e2 = evAt(W, G.q2);
    for (auto [L, u, v] : {std::make_tuple(Lol, w1, w2), std::make_tuple(Lor, e1, e2)}) {
      if (std::abs(idxOn(L, u) - idxOn(L, v)) != 1) die("messy: river mouth not one segment");
      skipSeg.push_back(std::make_pair(std::min(u, v), std::max(u, v)));
    }
    std::sort(skipSeg.begin(), skipSeg.end());
    makeIsland();
    makeExtent();
    const size_t nbr = G.brLl.size();
    Feat ft;
    ft.kind = F_RIVER;
    const int xw1 = evAt(X0, G.q1), xw2 = evAt(X0, G.q2), xe1 = evAt(X1, G.q1), xe2 = evAt(X1, G.q2);
    ft.polys.push_back({Ring{point(ext[static_cast<size_t>(iL2)]), point(ext[static_cast<size_t>(iL1)]), piece(G.beltSL, w1, xw1),
                            piece(G.brLl[0], xw1, xw2), piece(G.beltNL, xw2, w2)}});
    for (size_t i = 0; i + 1 < nbr; ++i) {
      const int s0 = evAt(G.bR[i], G.q1), s1 = evAt(G.bL[i + 1], G.q1), n1 = evAt(G.bL[i + 1], G.q2), n0 = evAt(G.bR[i], G.q2);
      std::vector<Ring> poly = {Ring{piece(G.canalS[i].line, s0, s1), piece(G.brLl[i + 1], s1, n1), piece(G.canalN[i].line, n1, n0),
                                     piece(G.brLr[i], n0, s0)}};
      if (static_cast<int>(i) == islandStretch) poly.push_back(island);
      ft.polys.push_back(poly);
      ++unparcelledFaces;
    }
    ft.polys.push_back({Ring{piece(G.beltSR, xe1, e1), point(ext[static_cast<size_t>(iR1)]), point(ext[static_cast<size_t>(iR2)]),
                            piece(G.beltNR, e2, xe2), piece(G.brLr[nbr - 1], xe2, xe1)}});
    feats.insert(feats.begin(), ft);
  }
  void makeMessy() {
    if (messy) {
      makeGaps();
      unparcelledFaces += nGaps + nSlivers;
      makeRiver();
    } else if (wantExtent) {
      makeExtent();
    }
  }
  bool skipped(int u, int v) const {
    return std::binary_search(skipSeg.begin(), skipSeg.end(), std::make_pair(std::min(u, v), std::max(u, v)));
  }

  // ================================================== postcodes and truth
  int allocCode(int d) {
    if (distCount[static_cast<size_t>(d)] >= kPairs) {
      distNum[static_cast<size_t>(d)] = nextSpare++;
      distCount[static_cast<size_t>(d)] = 0;
    }
    return distNum[static_cast<size_t>(d)] * 1000 + distCount[static_cast<size_t>(d)]++;
  }
  void postcodes() {
    std::sort(fronts.begin(), fronts.end(), [](const Front& a, const Front& b) {
      return a.key != b.key ? a.key < b.key : a.ord < b.ord;
    });
    std::vector<std::vector<int>> codes(parcels.size());
    for (size_t g0 = 0; g0 < fronts.size();) {
      size_t g1 = g0;
      while (g1 < fronts.size() && fronts[g1].key == fronts[g0].key) ++g1;
      Rng R(mix(seed, 0x504F5354ULL, fronts[g0].key));
      const int d = fronts[g0].district;
      int remaining = 0;
      for (size_t i = g0; i < g1; ++i) {
        const Parcel& p = parcels[static_cast<size_t>(fronts[i].parcel)];
        if (p.culture == C_BUILT && !p.apt) ++remaining;
      }
      // runs of about 16 addresses: split what is left of the side evenly
      auto plan = [&R](int rem) {
        const int k = std::max(1, static_cast<int>(std::lround(rem / 16.0)));
        return std::max(8, std::min(25, static_cast<int>(std::lround(static_cast<double>(rem) / k)) + R.range(-2, 2)));
      };
      int code = -1, cnt = 0, target = plan(remaining);
      for (size_t i = g0; i < g1; ++i) {
        const int pi = fronts[i].parcel;
        Parcel& p = parcels[static_cast<size_t>(pi)];
        if (p.culture != C_BUILT) continue;
        std::vector<int>& cs = codes[static_cast<size_t>(pi)];
        if (p.apt) {
          if (code < 0 || cnt >= target) code = allocCode(d);
          cs.push_back(code);
          for (int k = 1; k < p.apt; ++k) cs.push_back(code = allocCode(d));
          cnt = 0;
          target = plan(remaining);
        } else {
          if (code < 0 || (cnt >= target && remaining >= 6) || cnt >= 25) {
            if (code >= 0) target = plan(remaining);
            code = allocCode(d);
            cnt = 0;
          }
          cs.push_back(code);
          ++cnt;
          --remaining;
        }
      }
      // truth: maximal runs of neighbouring parcels with the same single postcode
      size_t i = g0;
      while (i < g1) {
        const auto& ci = codes[static_cast<size_t>(fronts[i].parcel)];
        if (ci.size() != 1) {
          ++i;
          continue;
        }
        size_t k = i + 1;
        while (k < g1) {
          const auto& ck = codes[static_cast<size_t>(fronts[k].parcel)];
          if (ck.size() != 1 || ck[0] != ci[0]) break;
          ++k;
        }
        TruthSeq t;
        t.code = ci[0];
        t.street = static_cast<int>(fronts[i].key / 2);
        t.side = (fronts[i].key & 1) ? 'R' : 'L';
        t.pOff = static_cast<int>(truthParcels.size());
        t.pLen = static_cast<int>(k - i);
        for (size_t m = i; m < k; ++m) truthParcels.push_back(fronts[m].parcel);
        t.sideLine = fronts[i].sideLine;
        t.fa = fronts[i].fa;
        t.fb = fronts[k - 1].fb;
        t.clLine = fronts[i].clLine;
        t.hAxis = fronts[i].hAxis;
        const P2 a = vx[static_cast<size_t>(t.fa)], b = vx[static_cast<size_t>(t.fb)];
        t.ca = t.hAxis ? onLineX(t.clLine, a.x) : onLineY(t.clLine, a.y);
        t.cb = t.hAxis ? onLineX(t.clLine, b.x) : onLineY(t.clLine, b.y);
        truth.push_back(t);
        i = k;
      }
      g0 = g1;
    }
    for (size_t pi = 0; pi < parcels.size(); ++pi) {
      if (codes[pi].empty()) continue;
      parcels[pi].pcOff = static_cast<int>(pcPool.size());
      parcels[pi].pcN = static_cast<uint8_t>(codes[pi].size());
      pcPool.insert(pcPool.end(), codes[pi].begin(), codes[pi].end());
    }
  }
  void designations() {
    Rng R(mix(seed, 0x44455349ULL));
    std::vector<int> cnt(static_cast<size_t>(secNX * secNY), 0);
    for (auto& p : parcels) {
      p.section = sectionOf(p.px, p.py);
      cnt[static_cast<size_t>(p.section)] += 1 + (R.chance(0.12) ? R.range(1, 3) : 0);
      p.number = cnt[static_cast<size_t>(p.section)];
    }
  }

  void build() {
    layoutNumbers();
    makeFrame();
    makeBlocks();
    makeStrips();
    subdivide();
    roadParcels();
    fieldsAndWater();
    makeMessy();
    postcodes();
    designations();
  }
  int countCulture(uint8_t c) const {
    int n = 0;
    for (auto& p : parcels) n += p.culture == c;
    return n;
  }
};

// ------------------------------------------------------------------ writer
struct Params {
  int N = 0;
  uint64_t seed = 1;
  int srid = 28992;
  double ox = 155000, oy = 463000;
  std::string prefix = "town", schema = "public";
  bool selfcheck = false;
  bool messy = false, extent = false;
};

struct Writer {
  const Town& T;
  const Params& P;
  Out& o;
  std::vector<int64_t> gx, gy;
  double rc = 1, rs = 0, cx = 0, cy = 0;
  std::vector<std::string> pairs = makeLetterPairs();
  std::string srid;
  Writer(const Town& t, const Params& p, Out& out) : T(t), P(p), o(out) {}

  int64_t GX(double x, double y) const { return std::llround((P.ox + rc * (x - cx) - rs * (y - cy)) * 1000.0); }
  int64_t GY(double x, double y) const { return std::llround((P.oy + rs * (x - cx) + rc * (y - cy)) * 1000.0); }
  void pt(double x, double y) { o.xy(GX(x, y), GY(x, y)); }
  void vtx(int v) { o.xy(gx[static_cast<size_t>(v)], gy[static_cast<size_t>(v)]); }
  std::string tbl(const char* t) const { return P.schema + "." + P.prefix + "_" + t; }
  std::string postcode(int code) const {
    char b[16];
    std::snprintf(b, sizeof b, "%04d", code / 1000);
    return std::string(b) + pairs[static_cast<size_t>(code % 1000)];
  }
  std::string pid(const Parcel& p) const {
    char b[40];
    std::snprintf(b, sizeof b, "GEN%02d %c %d", p.section / 26, 'A' + p.section % 26, p.number);
    return b;
  }
  // points along an arc from u to v (exclusive), local frame
  void arcPoints(int arc, P2 u, P2 v, int n, std::vector<P2>& outp) const {  // n <= 0: automatic
    const ArcG& a = T.arcs[static_cast<size_t>(arc)];
    const double a0 = std::atan2(u.y - a.cy, u.x - a.cx), a1 = std::atan2(v.y - a.cy, v.x - a.cx);
    const double am = std::atan2(a.my - a.cy, a.mx - a.cx);
    auto nrm = [](double x) {
      while (x < 0) x += 2 * kPi;
      while (x >= 2 * kPi) x -= 2 * kPi;
      return x;
    };
    double d = nrm(a1 - a0);
    if (nrm(am - a0) > d) d -= 2 * kPi;
    if (n <= 0) n = std::max(2, static_cast<int>(std::ceil(std::fabs(d) / (kPi / 2) * 32)));  // as ST_CurveToLine
    for (int k = 1; k < n; ++k) {
      const double t = a0 + d * k / n;
      outp.push_back(P2{a.cx + a.r * std::cos(t), a.cy + a.r * std::sin(t)});
    }
  }

  std::map<std::string, std::string> meta;

  void run() {
    Rng rr(mix(P.seed, 0x524F54ULL));
    const double rot = rr.uni(-0.5, 0.5);
    rc = std::cos(rot);
    rs = std::sin(rot);
    cx = T.W / 2;
    cy = T.H / 2;
    srid = "SRID=" + std::to_string(P.srid) + ";";
    const size_t V = T.vx.size();
    gx.resize(V);
    gy.resize(V);
    int64_t xmin = INT64_MAX, ymin = INT64_MAX, xmax = INT64_MIN, ymax = INT64_MIN;
    for (size_t i = 0; i < V; ++i) {
      gx[i] = GX(T.vx[i].x, T.vx[i].y);
      gy[i] = GY(T.vx[i].x, T.vx[i].y);
    }
    for (double px : {0.0, T.W})
      for (double py : {0.0, T.H}) {
        xmin = std::min(xmin, GX(px, py));
        xmax = std::max(xmax, GX(px, py));
        ymin = std::min(ymin, GY(px, py));
        ymax = std::max(ymax, GY(px, py));
      }
    header();
    const int nEdges = edges();
    // ---- parcels
    o.str("COPY " + tbl("parcels") + " (parcel_id, geom, culture_code, postcode) FROM stdin;\n");
    std::map<int, int> cultures;
    int apts = 0, addressed = 0;
    for (const Parcel& p : T.parcels) {
      o.str(pid(p));
      o.put('\t');
      o.str(srid);
      o.str("POINT(");
      pt(p.px, p.py);
      o.str(")\t");
      o.i64(p.culture);
      o.put('\t');
      if (p.pcN == 0) {
        o.str("\\N");
      } else {
        ++addressed;
        if (p.pcN > 1) ++apts;
        o.put('{');
        for (int k = 0; k < p.pcN; ++k) {
          if (k) o.put(',');
          o.str(postcode(T.pcPool[static_cast<size_t>(p.pcOff + k)]));
        }
        o.put('}');
      }
      o.put('\n');
      ++cultures[p.culture];
    }
    o.str("\\.\n\n");
    // ---- buildings
    o.str("COPY " + tbl("buildings") + " (building_id, parcel_id, geom) FROM stdin;\n");
    for (size_t i = 0; i < T.bldgs.size(); ++i) {
      const Bldg& b = T.bldgs[i];
      o.i64(static_cast<int64_t>(i) + 1);
      o.put('\t');
      o.str(pid(T.parcels[static_cast<size_t>(b.parcel)]));
      o.put('\t');
      o.str(srid);
      o.str("POLYGON((");
      const double xs[5] = {b.x0, b.x1, b.x1, b.x0, b.x0}, ys[5] = {b.y0, b.y0, b.y1, b.y1, b.y0};
      for (int k = 0; k < 5; ++k) {
        if (k) o.put(',');
        pt(xs[k], ys[k]);
      }
      o.str("))\n");
    }
    o.str("\\.\n\n");
    // ---- centrelines
    o.str("COPY " + tbl("centrelines") + " (street_id, name, width, geom) FROM stdin;\n");
    for (size_t i = 0; i < T.streets.size(); ++i) {
      const StreetSeg& s = T.streets[i];
      o.i64(static_cast<int64_t>(i) + 1);
      o.put('\t');
      o.str(T.names.names[static_cast<size_t>(s.name)]);
      o.put('\t');
      o.mm(std::llround(s.w * 1000));
      o.put('\t');
      o.str(srid);
      o.str("LINESTRING(");
      pt(s.x0, s.y0);
      o.put(',');
      pt(s.x1, s.y1);
      o.str(")\n");
    }
    o.str("\\.\n\n");
    const int nTruth = truth();
    if (!T.feats.empty()) features();
    // ---- meta
    std::map<int, int> distinct;
    for (int c : T.pcPool) distinct[c] = 1;
    std::map<int, int> areas;
    for (auto& kv : distinct) areas[kv.first / 1000] = 1;
    auto put = [&](const std::string& k, const std::string& v) { meta[k] = v; };
    put("generator", kVersion);
    put("seed", std::to_string(P.seed));
    put("requested_parcels", std::to_string(P.N));
    put("parcels", std::to_string(T.parcels.size()));
    for (auto& kv : cultures) put("parcels_culture_" + std::to_string(kv.first), std::to_string(kv.second));
    put("parcels_addressed", std::to_string(addressed));
    put("apartment_parcels", std::to_string(apts));
    put("postcodes", std::to_string(distinct.size()));
    put("postcode_areas_4digit", std::to_string(areas.size()));
    put("edges", std::to_string(nEdges));
    put("edges_with_arcs", std::to_string(arcEdges));
    put("nodes", std::to_string(nNodes));
    put("buildings", std::to_string(T.bldgs.size()));
    put("centrelines", std::to_string(T.streets.size()));
    put("canal_centrelines", std::to_string(T.canalStreets));
    put("truth_polygons", std::to_string(nTruth));
    put("road_parcels", std::to_string(T.nRoadParcels));
    put("bands", std::to_string(T.nb));
    put("through_streets", std::to_string(T.nInt + 1));
    put("blocks", std::to_string(T.blocks.size()));
    put("srid", std::to_string(P.srid));
    {
      char b[160];
      std::snprintf(b, sizeof b, "%.3f %.3f %.3f %.3f", xmin / 1000.0, ymin / 1000.0, xmax / 1000.0, ymax / 1000.0);
      put("bbox", b);
      std::snprintf(b, sizeof b, "%.3f %.3f", P.ox, P.oy);
      put("origin", b);
      std::snprintf(b, sizeof b, "%.4f", rot * 180 / kPi);
      put("rotation_deg", b);
      std::snprintf(b, sizeof b, "%.4f", T.f);
      put("frontage_scale", b);
      std::snprintf(b, sizeof b, "%.1f %.1f", T.W, T.H);
      put("size_m", b);
    }
    put("planar_faces_expected", std::to_string(eulerFaces));
    if (!T.feats.empty()) {
      if (T.messy) {
        put("messy", "on");
        put("river_centrelines", std::to_string(T.riverStreets));
        put("river_name", T.names.names[static_cast<size_t>(T.gaps[static_cast<size_t>(T.riverGap)].canalName)]);
        char b[64];
        std::snprintf(b, sizeof b, "%.3f", T.riverW);
        put("river_width_m", b);
        put("island_parcels", std::to_string(T.islandParcels));
        put("unparcelled_faces", std::to_string(T.unparcelledFaces));
      }
      put("extent", "on");
      static const char* const kinds[] = {"river", "gap", "sliver", "margin", "island"};
      for (int k = 0; k < 5; ++k) put(std::string("features_") + kinds[k], std::to_string(featCount[k]));
    }
    put("anomalies", std::to_string(T.anomalies + truthAnomalies));
    o.str("COPY " + tbl("meta") + " (key, value) FROM stdin;\n");
    for (auto& kv : meta) {
      o.str(kv.first);
      o.put('\t');
      o.str(kv.second);
      o.put('\n');
    }
    o.str("\\.\n\n");
    footer();
  }

  void header() {
    const std::string g = std::to_string(P.srid);
    o.str("-- ");
    o.str(kVersion);
    o.str(": synthetic cadastral town, requested parcels " + std::to_string(P.N) + ", seed " + std::to_string(P.seed) + "\n");
    o.str("\\set ON_ERROR_STOP on\nSET client_min_messages = warning;\nBEGIN;\n");
    o.str("CREATE EXTENSION IF NOT EXISTS postgis;\n");
    o.str("CREATE SCHEMA IF NOT EXISTS " + P.schema + ";\n");
    const bool feat = !T.feats.empty();
    o.str("DROP TABLE IF EXISTS " + tbl("edges") + ", " + tbl("parcels") + ", " + tbl("buildings") + ", " +
          tbl("centrelines") + ", " + tbl("truth") + ", " + tbl("meta") +
          (feat ? ", " + tbl("extent") + ", " + tbl("features") : std::string()) + ";\n");
    o.str("CREATE TABLE " + tbl("edges") + " (edge_id bigint NOT NULL, geom geometry(Geometry, " + g + ") NOT NULL);\n");
    o.str("CREATE TABLE " + tbl("parcels") + " (parcel_id text NOT NULL, geom geometry(Point, " + g +
          ") NOT NULL, culture_code text NOT NULL, postcode text[]);\n");
    o.str("CREATE TABLE " + tbl("buildings") + " (building_id bigint NOT NULL, parcel_id text NOT NULL, geom geometry(Polygon, " +
          g + ") NOT NULL);\n");
    o.str("CREATE TABLE " + tbl("centrelines") + " (street_id int NOT NULL, name text, width float8, geom geometry(LineString, " +
          g + ") NOT NULL);\n");
    o.str("CREATE TABLE " + tbl("truth") + " (postcode text NOT NULL, street_id int NOT NULL, side char(1) NOT NULL, geom geometry(Polygon, " +
          g + ") NOT NULL);\n");
    if (feat) {
      o.str("CREATE TABLE " + tbl("extent") + " (geom geometry(Polygon, " + g + ") NOT NULL);\n");
      o.str("CREATE TABLE " + tbl("features") + " (feature_id int NOT NULL, kind text NOT NULL, geom geometry(Geometry, " + g +
            ") NOT NULL);\n");
    }
    o.str("CREATE TABLE " + tbl("meta") + " (key text NOT NULL, value text);\n\n");
  }
  void footer() {
    o.str("ALTER TABLE " + tbl("edges") + " ADD PRIMARY KEY (edge_id);\n");
    o.str("ALTER TABLE " + tbl("parcels") + " ADD PRIMARY KEY (parcel_id);\n");
    o.str("ALTER TABLE " + tbl("buildings") + " ADD PRIMARY KEY (building_id);\n");
    o.str("ALTER TABLE " + tbl("centrelines") + " ADD PRIMARY KEY (street_id);\n");
    o.str("ALTER TABLE " + tbl("meta") + " ADD PRIMARY KEY (key);\n");
    for (const char* t : {"edges", "parcels", "buildings", "centrelines", "truth"})
      o.str("CREATE INDEX ON " + tbl(t) + " USING gist (geom);\n");
    o.str("CREATE INDEX ON " + tbl("buildings") + " (parcel_id);\n");
    if (!T.feats.empty()) {
      o.str("ALTER TABLE " + tbl("features") + " ADD PRIMARY KEY (feature_id);\n");
      o.str("CREATE INDEX ON " + tbl("features") + " USING gist (geom);\n");
    }
    o.str("COMMIT;\n");
    for (const char* t : {"edges", "parcels", "buildings", "centrelines", "truth", "meta"}) o.str("ANALYZE " + tbl(t) + ";\n");
    if (!T.feats.empty())
      for (const char* t : {"extent", "features"}) o.str("ANALYZE " + tbl(t) + ";\n");
  }

  // ---- --messy / --extent: the extent and the features
  void ringOut(const Town::Ring& r) {
    std::vector<P2> pts;
    std::vector<int> vs, ao;
    for (const Town::RItem& it : r) {
      if (it.line < 0) {
        pts.push_back(it.p);
        continue;
      }
      const Piece pc{it.line, it.from, it.to};
      T.expand(&pc, 1, vs, ao);
      for (int v : vs) pts.push_back(T.vx[static_cast<size_t>(v)]);
      pts.push_back(T.vx[static_cast<size_t>(it.to)]);
    }
    o.put('(');
    int64_t fx = 0, fy = 0, lx = 0, ly = 0;
    size_t k = 0;
    for (const P2& q : pts) {
      const int64_t x = GX(q.x, q.y), y = GY(q.x, q.y);
      if (k && x == lx && y == ly) continue;
      if (k) o.put(',');
      if (!k) {
        fx = x;
        fy = y;
      }
      o.xy(x, y);
      lx = x;
      ly = y;
      ++k;
    }
    if (lx != fx || ly != fy) {
      o.put(',');
      o.xy(fx, fy);
    }
    o.put(')');
  }
  void polyOut(const std::vector<Town::Ring>& rings) {
    o.put('(');
    for (size_t i = 0; i < rings.size(); ++i) {
      if (i) o.put(',');
      ringOut(rings[i]);
    }
    o.put(')');
  }
  void features() {
    Town::Ring er;
    for (const P2& q : T.ext) er.push_back(Town::point(q));
    o.str("COPY " + tbl("extent") + " (geom) FROM stdin;\n");
    o.str(srid);
    o.str("POLYGON");
    polyOut({er});
    o.str("\n\\.\n\n");
    o.str("COPY " + tbl("features") + " (feature_id, kind, geom) FROM stdin;\n");
    static const char* const kinds[] = {"river", "gap", "sliver", "margin", "island"};
    int id = 0;
    for (const Town::Feat& f : T.feats) {
      o.i64(++id);
      o.put('\t');
      o.str(kinds[f.kind]);
      o.put('\t');
      o.str(srid);
      if (f.polys.size() == 1) {
        o.str("POLYGON");
        polyOut(f.polys[0]);
      } else {
        o.str("MULTIPOLYGON(");
        for (size_t i = 0; i < f.polys.size(); ++i) {
          if (i) o.put(',');
          polyOut(f.polys[i]);
        }
        o.put(')');
      }
      o.put('\n');
      ++featCount[f.kind];
    }
    o.str("\\.\n\n");
  }
  int featCount[5] = {0, 0, 0, 0, 0};

  // ---- edges: chain the boundary graph's segments between topological nodes
  int arcEdges = 0, nNodes = 0;
  long long eulerFaces = 0;
  int edges() {
    std::vector<int> su, sv, sa;
    std::vector<int> seq;
    for (const Line& ln : T.lines) {
      if (!ln.graph) continue;
      seq.clear();
      seq.push_back(ln.a);
      for (auto& m : ln.mid) seq.push_back(m.second);
      seq.push_back(ln.b);
      for (size_t k = 0; k + 1 < seq.size(); ++k) {
        if (!T.skipSeg.empty() && T.skipped(seq[k], seq[k + 1])) continue;
        su.push_back(seq[k]);
        sv.push_back(seq[k + 1]);
        sa.push_back(ln.arc);
      }
    }
    const size_t V = T.vx.size(), E = su.size();
    std::vector<int> off(V + 1, 0);
    for (size_t i = 0; i < E; ++i) {
      ++off[static_cast<size_t>(su[i]) + 1];
      ++off[static_cast<size_t>(sv[i]) + 1];
    }
    for (size_t i = 0; i < V; ++i) off[i + 1] += off[i];
    std::vector<int> adj(static_cast<size_t>(off[V])), fill(off.begin(), off.end() - 1);
    for (size_t i = 0; i < E; ++i) {
      adj[static_cast<size_t>(fill[static_cast<size_t>(su[i])]++)] = static_cast<int>(i);
      adj[static_cast<size_t>(fill[static_cast<size_t>(sv[i])]++)] = static_cast<int>(i);
    }
    auto degree = [&](size_t v) { return off[v + 1] - off[v]; };
    std::vector<char> node(V, 0);
    long long usedV = 0;
    int dangles = 0;
    for (size_t v = 0; v < V; ++v) {
      const int d = degree(v);
      if (d == 0) continue;
      ++usedV;
      if (d == 1) ++dangles;
      node[v] = (d != 2 || T.forced[v]) ? 1 : 0;
      nNodes += node[v];
    }
    // components (Euler: bounded faces = E - V + C)
    {
      std::vector<int> uf(V);
      for (size_t i = 0; i < V; ++i) uf[i] = static_cast<int>(i);
      auto find = [&](int a) {
        while (uf[static_cast<size_t>(a)] != a) a = uf[static_cast<size_t>(a)] = uf[static_cast<size_t>(uf[static_cast<size_t>(a)])];
        return a;
      };
      for (size_t i = 0; i < E; ++i) uf[static_cast<size_t>(find(su[i]))] = find(sv[i]);
      long long comps = 0;
      for (size_t v = 0; v < V; ++v)
        if (degree(v) > 0 && find(static_cast<int>(v)) == static_cast<int>(v)) ++comps;
      eulerFaces = static_cast<long long>(E) - usedV + comps;
    }
    if (dangles) std::fprintf(stderr, "ppc_gentown: warning: %d dangling vertices\n", dangles);
    if (eulerFaces != static_cast<long long>(T.parcels.size()) + T.unparcelledFaces)
      std::fprintf(stderr, "ppc_gentown: warning: planar faces %lld != parcels %zu + unparcelled faces %d\n", eulerFaces,
                   T.parcels.size(), T.unparcelledFaces);
    o.str("COPY " + tbl("edges") + " (edge_id, geom) FROM stdin;\n");
    std::vector<char> used(E, 0);
    std::vector<int> cv, ca;
    int id = 0, rings = 0;
    auto walk = [&](int start, int s) {
      cv.assign(1, start);
      ca.clear();
      int cur = start;
      while (true) {
        used[static_cast<size_t>(s)] = 1;
        const int nx = su[static_cast<size_t>(s)] == cur ? sv[static_cast<size_t>(s)] : su[static_cast<size_t>(s)];
        cv.push_back(nx);
        ca.push_back(sa[static_cast<size_t>(s)]);
        cur = nx;
        if (node[static_cast<size_t>(cur)] || cur == start) break;
        const int a0 = adj[static_cast<size_t>(off[static_cast<size_t>(cur)])];
        const int a1 = adj[static_cast<size_t>(off[static_cast<size_t>(cur)]) + 1];
        s = a0 == s ? a1 : a0;
        if (used[static_cast<size_t>(s)]) break;
      }
      o.i64(++id);
      o.put('\t');
      writeEdgeGeom(cv, ca);
      o.put('\n');
    };
    for (size_t v = 0; v < V; ++v) {
      if (!node[v]) continue;
      for (int k = off[v]; k < off[v + 1]; ++k)
        if (!used[static_cast<size_t>(adj[static_cast<size_t>(k)])]) walk(static_cast<int>(v), adj[static_cast<size_t>(k)]);
    }
    for (size_t s = 0; s < E; ++s)
      if (!used[s]) {
        ++rings;
        walk(su[s], static_cast<int>(s));
      }
    if (rings) std::fprintf(stderr, "ppc_gentown: warning: %d isolated rings\n", rings);
    meta["isolated_rings"] = std::to_string(rings);
    o.str("\\.\n\n");
    return id;
  }
  void writeEdgeGeom(const std::vector<int>& cv, const std::vector<int>& ca) {
    bool anyArc = false;
    for (int a : ca) anyArc |= a >= 0;
    o.str(srid);
    if (!anyArc) {
      o.str("LINESTRING(");
      for (size_t k = 0; k < cv.size(); ++k) {
        if (k) o.put(',');
        vtx(cv[k]);
      }
      o.put(')');
      return;
    }
    ++arcEdges;
    auto arcStr = [&](size_t k) {
      const ArcG& g = T.arcs[static_cast<size_t>(ca[k])];
      o.str("CIRCULARSTRING(");
      vtx(cv[k]);
      o.put(',');
      pt(g.mx, g.my);
      o.put(',');
      vtx(cv[k + 1]);
      o.put(')');
    };
    if (ca.size() == 1) {
      arcStr(0);
      return;
    }
    o.str("COMPOUNDCURVE(");
    size_t k = 0;
    bool first = true;
    while (k < ca.size()) {
      if (!first) o.put(',');
      first = false;
      if (ca[k] >= 0) {
        arcStr(k);
        ++k;
        continue;
      }
      o.put('(');
      vtx(cv[k]);
      while (k < ca.size() && ca[k] < 0) {
        o.put(',');
        vtx(cv[k + 1]);
        ++k;
      }
      o.put(')');
    }
    o.put(')');
  }

  // ---- truth polygons: union of the run's parcels and the road half in front
  int truthAnomalies = 0;
  struct DS {
    int u, v, arc;
  };
  double ringArea(const std::vector<int>& vs) const {
    double a = 0;
    for (size_t i = 0; i < vs.size(); ++i) {
      const P2 p = T.vx[static_cast<size_t>(vs[i])], q = T.vx[static_cast<size_t>(vs[(i + 1) % vs.size()])];
      a += p.x * q.y - q.x * p.y;
    }
    return a / 2;
  }
  void addRing(std::vector<DS>& segs, const std::vector<int>& vs, const std::vector<int>& ao) const {
    const bool rev = ringArea(vs) < 0;
    const size_t n = vs.size();
    for (size_t i = 0; i < n; ++i) {
      const int a = vs[i], b = vs[(i + 1) % n];
      segs.push_back(rev ? DS{b, a, ao[i]} : DS{a, b, ao[i]});
    }
  }
  int truth() {
    o.str("COPY " + tbl("truth") + " (postcode, street_id, side, geom) FROM stdin;\n");
    int rows = 0;
    std::vector<DS> segs, keep;
    std::vector<int> vs, ao, tmp, tmpa;
    std::vector<P2> ap;
    for (const TruthSeq& t : T.truth) {
      segs.clear();
      for (int k = 0; k < t.pLen; ++k) {
        const Parcel& p = T.parcels[static_cast<size_t>(T.truthParcels[static_cast<size_t>(t.pOff + k)])];
        T.expand(&T.ringPool[static_cast<size_t>(p.ringOff)], p.ringLen, vs, ao);
        addRing(segs, vs, ao);
      }
      Piece a{t.sideLine, t.fa, t.fb}, b{t.clLine, t.cb, t.ca};
      T.expand(&a, 1, vs, ao);
      vs.push_back(t.fb);
      T.expand(&b, 1, tmp, tmpa);
      vs.insert(vs.end(), tmp.begin(), tmp.end());
      vs.push_back(t.ca);
      ao.assign(vs.size(), -1);
      addRing(segs, vs, ao);
      // cancel shared boundaries
      std::sort(segs.begin(), segs.end(), [](const DS& x, const DS& y) {
        const int xa = std::min(x.u, x.v), xb = std::max(x.u, x.v), ya = std::min(y.u, y.v), yb = std::max(y.u, y.v);
        return xa != ya ? xa < ya : (xb != yb ? xb < yb : x.u < y.u);
      });
      keep.clear();
      for (size_t i = 0; i < segs.size();) {
        size_t j = i;
        while (j < segs.size() && std::min(segs[j].u, segs[j].v) == std::min(segs[i].u, segs[i].v) &&
               std::max(segs[j].u, segs[j].v) == std::max(segs[i].u, segs[i].v))
          ++j;
        if (j - i == 1)
          keep.push_back(segs[i]);
        else if (!(j - i == 2 && segs[i].u != segs[i + 1].u))
          ++truthAnomalies;
        i = j;
      }
      std::sort(keep.begin(), keep.end(), [](const DS& x, const DS& y) { return x.u < y.u; });
      std::vector<char> done(keep.size(), 0);
      for (size_t s0 = 0; s0 < keep.size(); ++s0) {
        if (done[s0]) continue;
        vs.clear();
        ao.clear();
        size_t s = s0;
        while (!done[s]) {
          done[s] = 1;
          vs.push_back(keep[s].u);
          ao.push_back(keep[s].arc);
          auto it = std::lower_bound(keep.begin(), keep.end(), keep[s].v, [](const DS& x, int v) { return x.u < v; });
          size_t nx = static_cast<size_t>(it - keep.begin());
          while (nx < keep.size() && keep[nx].u == keep[s].v && done[nx]) ++nx;
          if (nx >= keep.size() || keep[nx].u != keep[s].v) break;
          s = nx;
        }
        if (vs.size() < 3 || ringArea(vs) <= 0) {
          ++truthAnomalies;
          continue;
        }
        if (s0 != 0) ++truthAnomalies;  // more than one ring
        o.str(postcode(t.code));
        o.put('\t');
        o.i64(t.street + 1);
        o.put('\t');
        o.put(t.side);
        o.put('\t');
        o.str(srid);
        o.str("POLYGON((");
        for (size_t i = 0; i < vs.size(); ++i) {
          if (i) o.put(',');
          vtx(vs[i]);
          if (ao[i] >= 0) {
            ap.clear();
            arcPoints(ao[i], T.vx[static_cast<size_t>(vs[i])], T.vx[static_cast<size_t>(vs[(i + 1) % vs.size()])], 0, ap);
            for (auto& q : ap) {
              o.put(',');
              pt(q.x, q.y);
            }
          }
        }
        o.put(',');
        vtx(vs[0]);
        o.str("))\n");
        ++rows;
      }
    }
    o.str("\\.\n\n");
    if (truthAnomalies) std::fprintf(stderr, "ppc_gentown: warning: %d truth polygon anomalies\n", truthAnomalies);
    return rows;
  }
};

// ------------------------------------------------------------ self check
void arcPts(const ArcG& a, P2 u, P2 v, int n, std::vector<P2>& outp) {
  const double a0 = std::atan2(u.y - a.cy, u.x - a.cx), a1 = std::atan2(v.y - a.cy, v.x - a.cx);
  const double am = std::atan2(a.my - a.cy, a.mx - a.cx);
  auto nrm = [](double x) {
    while (x < 0) x += 2 * kPi;
    while (x >= 2 * kPi) x -= 2 * kPi;
    return x;
  };
  double d = nrm(a1 - a0);
  if (nrm(am - a0) > d) d -= 2 * kPi;
  for (int k = 1; k < n; ++k) {
    const double t = a0 + d * k / n;
    outp.push_back(P2{a.cx + a.r * std::cos(t), a.cy + a.r * std::sin(t)});
  }
}
double areaArcs(const Town& T, const std::vector<int>& vs, const std::vector<int>& ao) {
  std::vector<P2> p;
  for (size_t i = 0; i < vs.size(); ++i) {
    p.push_back(T.vx[static_cast<size_t>(vs[i])]);
    if (ao[i] >= 0)
      arcPts(T.arcs[static_cast<size_t>(ao[i])], T.vx[static_cast<size_t>(vs[i])],
             T.vx[static_cast<size_t>(vs[(i + 1) % vs.size()])], 64, p);
  }
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const P2 q = p[i], r = p[(i + 1) % p.size()];
    a += q.x * r.y - r.x * q.y;
  }
  return a / 2;
}
void selfCheck(const Town& T) {
  int broken = 0, negative = 0;
  std::vector<double> sum(T.blocks.size(), 0);
  std::vector<int> vs, ao;
  for (const Parcel& p : T.parcels) {
    if (p.ringOff < 0) continue;
    const Piece* ps = &T.ringPool[static_cast<size_t>(p.ringOff)];
    for (int k = 0; k < p.ringLen; ++k)
      if (ps[k].to != ps[(k + 1) % p.ringLen].from) ++broken;
    T.expand(ps, p.ringLen, vs, ao);
    const double a = areaArcs(T, vs, ao);
    if (a <= 0) ++negative;
    sum[static_cast<size_t>(p.block)] += a;
  }
  double worst = 0;
  for (size_t b = 0; b < T.blocks.size(); ++b) {
    const Path ring = T.blockRing(T.blocks[b]);
    std::vector<Piece> ps;
    for (auto& s : ring.s) ps.push_back(Piece{s.line, s.v0, s.v1});
    T.expand(ps.data(), static_cast<int>(ps.size()), vs, ao);
    worst = std::max(worst, std::fabs(areaArcs(T, vs, ao) - sum[b]));
  }
  std::fprintf(stderr, "selfcheck: broken ring joints %d, non-CCW rings %d, worst block area mismatch %.6f m2, failed buildings %d\n", broken,
               negative, worst, T.failedBldg);
}

// ------------------------------------------------------------------ main
int usage(const std::string& msg) {
  if (!msg.empty()) std::fprintf(stderr, "ppc_gentown: %s\n", msg.c_str());
  std::fprintf(stderr,
               "usage: ppc_gentown --parcels N [--seed S=1] [--srid 28992] [--origin-x 155000] [--origin-y 463000]\n"
               "                   [--prefix town] [--schema public] [--messy] [--extent] [--selfcheck]\n"
               "  N: 100 .. 1000000 parcels (result within 10%%); writes a psql script to stdout\n"
               "  --selfcheck: also verify the parcel rings internally (report on stderr)\n"
               "  --messy: unparcelled land like a real cadastre: a river without parcels (bridges are road\n"
               "           parcels) with an island of unaddressed parcels, gaps and slivers between parcels, and\n"
               "           an irregular margin; adds <prefix>_extent and <prefix>_features\n"
               "  --extent: only the extent (and its margin feature), no other change to the town\n");
  return 2;
}
bool parseU64(const std::string& s, uint64_t& v) {
  if (s.empty() || s.size() > 20) return false;
  v = 0;
  for (char c : s) {
    if (c < '0' || c > '9') return false;
    const uint64_t d = static_cast<uint64_t>(c - '0');
    if (v > (UINT64_MAX - d) / 10) return false;
    v = v * 10 + d;
  }
  return true;
}
bool parseNum(const std::string& s, double& v) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  v = std::strtod(s.c_str(), &end);
  return errno == 0 && end && *end == 0 && std::isfinite(v);
}
bool identOk(const std::string& s) {
  if (s.empty() || s.size() > 40) return false;
  for (size_t i = 0; i < s.size(); ++i) {
    const char c = s[i];
    const bool ok = (c >= 'a' && c <= 'z') || c == '_' || (i > 0 && c >= '0' && c <= '9');
    if (!ok) return false;
  }
  return true;
}
void dims(Town& T, double n, double aspect) {
  const double ppb = T.small ? 25 : 47;
  const double blk = std::max(3.0, n / ppb);
  const double pitchY = (T.small ? 52 : 80) + 11, pitchX = (T.small ? 80 : 150) + 11;
  double bpb = std::sqrt(blk * pitchY / pitchX * aspect);
  T.nb = std::max(2, static_cast<int>(std::lround(blk / bpb)));
  bpb = blk / T.nb;
  T.nInt = std::max(1, static_cast<int>(std::lround(bpb / (T.small ? 2.5 : 2.2))));
  T.bpi = std::max(1.0, bpb / T.nInt);
}

}  // namespace

int main(int argc, char** argv) {
  const auto t0 = std::chrono::steady_clock::now();
  Params P;
  bool haveN = false;
  for (int i = 1; i < argc; ++i) {
    std::string a = argv[i], v;
    if (a == "--help" || a == "-h") {
      usage("");
      return 0;
    }
    if (a == "--selfcheck") {
      P.selfcheck = true;
      continue;
    }
    if (a == "--messy") {
      P.messy = true;
      continue;
    }
    if (a == "--extent") {
      P.extent = true;
      continue;
    }
    const size_t eq = a.find('=');
    if (a.rfind("--", 0) == 0 && eq != std::string::npos) {
      v = a.substr(eq + 1);
      a = a.substr(0, eq);
    } else {
      if (i + 1 >= argc) return usage("missing value for " + a);
      v = argv[++i];
    }
    uint64_t u = 0;
    double d = 0;
    if (a == "--parcels") {
      if (!parseU64(v, u) || u < 100 || u > 1000000) return usage("--parcels must be an integer between 100 and 1000000");
      P.N = static_cast<int>(u);
      haveN = true;
    } else if (a == "--seed") {
      if (!parseU64(v, u)) return usage("--seed must be a non-negative integer");
      P.seed = u;
    } else if (a == "--srid") {
      if (!parseU64(v, u) || u < 1 || u > 999999) return usage("--srid must be a positive integer");
      P.srid = static_cast<int>(u);
    } else if (a == "--origin-x" || a == "--origin-y") {
      if (!parseNum(v, d) || std::fabs(d) > 1e9) return usage(a + " must be a number");
      (a == "--origin-x" ? P.ox : P.oy) = d;
    } else if (a == "--prefix" || a == "--schema") {
      if (!identOk(v)) return usage(a + " must match [a-z_][a-z0-9_]* (at most 40 characters)");
      (a == "--prefix" ? P.prefix : P.schema) = v;
    } else {
      return usage("unknown option " + a);
    }
  }
  if (!haveN) return usage("--parcels is required");

  // Size the town: build and count; tune the frontage scale f on a layout
  // (fine), change the layout's size when f alone cannot get there (coarse).
  double scale = 1.0, bestErr = 1e300, bestScale = 1.0, bestF = 1.0;
  bool lastIsBest = false, done = false;
  Town* T = nullptr;
  int builds = 0;
  const int maxBuilds = P.N > 200000 ? 5 : 24;
  double aspect = 1.0, bestAspect = 1.0;
  int layouts = 0;
  auto attempt = [&](double sc, double ff) {
    delete T;
    T = new Town();
    T->seed = P.seed;
    T->targetN = P.N;
    T->small = P.N < 4000;
    T->f = ff;
    T->messy = P.messy;
    T->wantExtent = P.extent || P.messy;
    dims(*T, P.N * sc, aspect);
    T->build();
    ++builds;
    const double c = static_cast<double>(T->parcels.size());
    const double err = std::fabs(c - P.N) / P.N;
    lastIsBest = err < bestErr;
    if (lastIsBest) {
      bestErr = err;
      bestScale = sc;
      bestF = ff;
      bestAspect = aspect;
    }
    if (err <= 0.03) done = true;
    return c;
  };
  while (!done && builds < maxBuilds) {
    double f = 1.0;
    const double c1 = attempt(scale, f);
    double c = c1;
    for (int k = 0; k < 3 && !done && builds < maxBuilds; ++k) {
      const double fn = std::max(0.75, std::min(1.35, f * (1 + (c / P.N - 1) / 0.8)));
      if (std::fabs(fn - f) < 1e-3) break;
      f = fn;
      c = attempt(scale, f);
    }
    scale /= std::pow(c1 / P.N, 0.9);
    static const double kAspects[] = {1.0, 1.6, 0.62, 1.3, 0.77, 2.0, 0.5};
    aspect = kAspects[++layouts % 7];
  }
  if (!lastIsBest) {
    delete T;
    T = new Town();
    T->seed = P.seed;
    T->targetN = P.N;
    T->small = P.N < 4000;
    T->f = bestF;
    T->messy = P.messy;
    T->wantExtent = P.extent || P.messy;
    dims(*T, P.N * bestScale, bestAspect);
    T->build();
  }
  if (bestErr > 0.1) std::fprintf(stderr, "ppc_gentown: warning: %zu parcels for %d requested\n", T->parcels.size(), P.N);
  if (P.selfcheck) selfCheck(*T);
  const auto t1 = std::chrono::steady_clock::now();
  size_t nEdges = 0;
  {
    Out o(stdout);
    Writer w(*T, P, o);
    w.run();
    nEdges = static_cast<size_t>(std::atol(w.meta["edges"].c_str()));
  }
  std::fflush(stdout);
  const auto t2 = std::chrono::steady_clock::now();
  std::fprintf(stderr,
               "ppc_gentown: %zu parcels (11: %d, 41: %d, 55: %d, 57: %d, 63: %d, 89: %d), %zu edges, %zu buildings; "
               "model %.2f s (%d builds), output %.2f s\n",
               T->parcels.size(), T->countCulture(C_BUILT), T->countCulture(C_ROAD), T->countCulture(C_PARK),
               T->countCulture(C_GARDEN), T->countCulture(C_FIELD), T->countCulture(C_WATER), nEdges, T->bldgs.size(),
               std::chrono::duration<double>(t1 - t0).count(), builds, std::chrono::duration<double>(t2 - t1).count());
  if (P.messy)
    std::fprintf(stderr, "ppc_gentown: messy: river %.1f m wide, island of %d parcels, %d gaps, %d slivers, %d unparcelled faces\n",
                 T->riverW, T->islandParcels, T->nGaps, T->nSlivers, T->unparcelledFaces);
  delete T;
  return 0;
}
