// template_search.cpp - exhaustive search for hex meshes of the "edge" refinement template.
//
// Given the forced boundary quadrangulation of the cube (geometry file from geometry.py) and a
// list of concrete interior point sets, decide for each set whether a conforming mesh of valid
// hexahedra exists whose vertices are the boundary points plus (a subset of) the interior points.
//
// Two modes:
//   exact  : enumerate every valid hex, prune with the face-partner fixpoint, then run an
//            exact-cover DFS over the survivors (prints "sols N" per set).
//   filter : a cheaper necessary condition (demand-driven, no full enumeration); sets that fail
//            it have no mesh. Survivors are printed in input format, to be fed to "exact".
//
// Both modes use only necessary conditions for pruning, so "no mesh" is a proof (for that point
// set), while solutions found by the DFS are complete meshes satisfying all checked conditions.
// All geometry is in exact integer arithmetic (coordinates are integers in units of
// 1/(3*scale) of the cube side).
//
// Usage:
//   template_search exact  GEOM SETS SCALE MAXHEX [--corner-only]
//   template_search filter GEOM SETS SCALE
// SETS lines: "k x1 y1 z1 ... xk yk zk" (interior points, units of 1/scale of a third).
// C++17, builds with: g++ -O2 -std=c++17 -o template_search template_search.cpp

#include <algorithm>
#include <array>
#include <chrono>
#include <climits>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <set>
#include <string>
#include <unordered_map>
#include <vector>

namespace {

using Point = std::array<long long, 3>;
using Hex = std::array<int, 8>;   // vertex labels in VTK_HEXAHEDRON order
using Quad = std::array<int, 4>;

// Corner c of a hex with its three edge neighbours, ordered so that det > 0 for a positive hex.
constexpr int kCorner[8][4] = {{0, 1, 3, 4}, {1, 2, 0, 5}, {2, 3, 1, 6}, {3, 0, 2, 7},
                               {4, 7, 5, 0}, {5, 4, 6, 1}, {6, 5, 7, 2}, {7, 6, 4, 3}};
// The six faces, each ordered so that its right-hand normal points out of the hex.
constexpr int kFaces[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4},
                              {1, 2, 6, 5}, {2, 3, 7, 6}, {3, 0, 4, 7}};
// Order in which hex slots are filled: v0 first, then its neighbours (so the symmetry-breaking
// rules below can be applied early), then the rest.
constexpr int kFillOrder[8] = {0, 1, 3, 4, 2, 5, 7, 6};
constexpr int kAdjacent[8][3] = {{1, 3, 4}, {0, 2, 5}, {1, 3, 6}, {0, 2, 7},
                                 {0, 5, 7}, {1, 4, 6}, {2, 5, 7}, {3, 4, 6}};

long long det3(const Point& o, const Point& a, const Point& b, const Point& c) {
  const long long ax = a[0] - o[0], ay = a[1] - o[1], az = a[2] - o[2];
  const long long bx = b[0] - o[0], by = b[1] - o[1], bz = b[2] - o[2];
  const long long cx = c[0] - o[0], cy = c[1] - o[1], cz = c[2] - o[2];
  return ax * (by * cz - bz * cy) - ay * (bx * cz - bz * cx) + az * (bx * cy - by * cx);
}

// Boundary of the cube, read from the geometry file and scaled to integer lattice units.
struct Boundary {
  int numPoints = 0;
  std::vector<Point> points;
  std::vector<Quad> quads;
};

Boundary readBoundary(const char* path, int scale) {
  FILE* f = std::fopen(path, "r");
  if (!f) { std::fprintf(stderr, "cannot open %s\n", path); std::exit(1); }
  Boundary b;
  int numQuads = 0, unused = 0;
  if (std::fscanf(f, "%d %d %d", &b.numPoints, &numQuads, &unused) != 3) std::exit(1);
  b.points.resize(b.numPoints);
  for (auto& p : b.points) {
    if (std::fscanf(f, "%lld %lld %lld", &p[0], &p[1], &p[2]) != 3) std::exit(1);
    for (auto& c : p) c *= scale;
  }
  b.quads.resize(numQuads);
  for (auto& q : b.quads)
    if (std::fscanf(f, "%d %d %d %d", &q[0], &q[1], &q[2], &q[3]) != 4) std::exit(1);
  std::fclose(f);
  return b;
}

// Reads the next point set; returns false at end of file.
bool readPointSet(FILE* f, std::vector<Point>* pts) {
  int k = 0;
  if (std::fscanf(f, "%d", &k) != 1) return false;
  pts->assign(k, Point{});
  for (auto& p : *pts)
    if (std::fscanf(f, "%lld %lld %lld", &p[0], &p[1], &p[2]) != 3) return false;
  return true;
}

// Face cycle packed into 20 bits (5 bits per label; labels < 32), rotated so the smallest
// label comes first. Direction is kept, so a cycle and its reverse get different keys.
uint32_t cycleKey(const int* f) {
  int m = 0;
  for (int k = 1; k < 4; k++) if (f[k] < f[m]) m = k;
  uint32_t key = 0;
  for (int j = 0; j < 4; j++) key = (key << 5) | static_cast<uint32_t>(f[(m + j) & 3]);
  return key;
}

// Undirected face key (same for a cycle and its reverse) plus orientation sign.
std::pair<uint32_t, int> undirectedKey(const int* f) {
  const int rev[4] = {f[0], f[3], f[2], f[1]};
  const uint32_t a = cycleKey(f), b = cycleKey(rev);
  return a < b ? std::make_pair(a, +1) : std::make_pair(b, -1);
}

uint32_t vertexSetKey(const int* f) {
  int s[4] = {f[0], f[1], f[2], f[3]};
  std::sort(s, s + 4);
  return cycleKey(s);
}

// One concrete point set: boundary points followed by interior points, with the rules that a
// candidate hex must satisfy. Every rule is a necessary condition for a hex of a conforming
// mesh of valid trilinear hexes with the given boundary quadrangulation.
class Instance {
 public:
  Instance(const Boundary& b, const std::vector<Point>& interior, int scale, int sampleDiv)
      : numBoundary_(b.numPoints), sampleDiv_(sampleDiv) {
    points_ = b.points;
    points_.insert(points_.end(), interior.begin(), interior.end());
    n_ = static_cast<int>(points_.size());
    if (n_ > 32) { std::fprintf(stderr, "at most 32 points supported\n"); std::exit(1); }
    // Which cube faces each boundary point lies on (bit 2a: coordinate a = 0; 2a+1: = max).
    faceMask_.assign(n_, 0);
    for (int i = 0; i < numBoundary_; i++)
      for (int a = 0; a < 3; a++) {
        if (points_[i][a] == 0) faceMask_[i] |= 1 << (2 * a);
        if (points_[i][a] == 3LL * scale) faceMask_[i] |= 1 << (2 * a + 1);
      }
    std::vector<std::vector<char>> isQuadEdge(n_, std::vector<char>(n_, 0));
    for (const auto& q : b.quads) {
      for (int j = 0; j < 4; j++) isQuadEdge[q[j]][q[(j + 1) % 4]] = isQuadEdge[q[(j + 1) % 4]][q[j]] = 1;
      quadVertexSets_.insert(vertexSetKey(q.data()));
      boundaryCycles_.insert(cycleKey(q.data()));
      const int rev[4] = {q[0], q[3], q[2], q[1]};
      boundaryCycles_.insert(cycleKey(rev));
    }
    // Rule 1 (boundary edges): a straight hex edge between two points on a common cube face
    // lies in that face, so it must be an edge of the boundary quadrangulation.
    allowed_.assign(n_, 0);
    for (int a = 0; a < n_; a++)
      for (int c = 0; c < n_; c++) {
        if (a == c) continue;
        const bool sameFace = a < numBoundary_ && c < numBoundary_ && (faceMask_[a] & faceMask_[c]);
        if (!sameFace || isQuadEdge[a][c]) allowed_[a] |= 1u << c;
      }
    // Interior sample points of the parametric cube, centre first (fails early on folded hexes).
    std::vector<std::pair<int, std::array<int, 3>>> s;
    for (int i = 0; i <= sampleDiv_; i++)
      for (int j = 0; j <= sampleDiv_; j++)
        for (int k = 0; k <= sampleDiv_; k++)
          s.push_back({std::abs(2 * i - sampleDiv_) + std::abs(2 * j - sampleDiv_) + std::abs(2 * k - sampleDiv_), {i, j, k}});
    std::stable_sort(s.begin(), s.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (const auto& e : s) samples_.push_back(e.second);
    if (sampleDiv_ == 0) samples_.clear();  // corner-only mode
    // Corner determinants are checked as soon as a corner and its 3 neighbours are placed.
    for (int c = 0; c < 8; c++) {
      int last = 0;
      for (int k = 0; k < 4; k++)
        for (int s2 = 0; s2 < 8; s2++) if (kFillOrder[s2] == kCorner[c][k]) last = std::max(last, s2);
      cornersAtStep_[last].push_back(c);
    }
  }

  int size() const { return n_; }
  int numBoundary() const { return numBoundary_; }
  const Point& point(int i) const { return points_[i]; }
  bool isBoundaryCycle(const int* f) const { return boundaryCycles_.count(cycleKey(f)) > 0; }
  bool isQuadVertexSet(const int* f) const { return quadVertexSets_.count(vertexSetKey(f)) > 0; }

  // Enumerate valid hexes. fixed[slot] >= 0 pins a slot to a label. With canonical=true each
  // oriented hex is produced once: v0 is its smallest label (leaves 3 rotations about the
  // v0-v6 diagonal) and v1 is the smallest of v0's neighbours (picks one of them).
  void enumerate(const std::array<int, 8>& fixed, bool canonical, bool stopAtFirst, std::vector<Hex>* out) {
    fixed_ = fixed; canonical_ = canonical; stopAtFirst_ = stopAtFirst; found_ = false; out_ = out;
    recurse(0, 0);
  }

 private:
  void recurse(int step, uint32_t used) {
    if (found_) return;
    if (step == 8) {
      if (leafOK()) { out_->push_back(h_); found_ = stopAtFirst_; }
      return;
    }
    const int slot = kFillOrder[step];
    uint32_t m = (n_ == 32 ? 0xffffffffu : ((1u << n_) - 1)) & ~used;
    if (fixed_[slot] >= 0) m &= 1u << fixed_[slot];
    for (int k = 0; k < 3; k++) {
      const int nb = kAdjacent[slot][k];
      for (int s = 0; s < step; s++) if (kFillOrder[s] == nb) { m &= allowed_[h_[nb]]; break; }
    }
    if (canonical_ && step > 0) m &= ~((2u << h_[0]) - 1);
    if (canonical_ && (slot == 3 || slot == 4)) m &= ~((2u << h_[1]) - 1);
    while (m) {
      const int v = __builtin_ctz(m);
      m &= m - 1;
      h_[slot] = v;
      bool ok = true;
      // Rule 3: corner Jacobians > 0.
      for (int c : cornersAtStep_[step]) {
        if (det3(points_[h_[kCorner[c][0]]], points_[h_[kCorner[c][1]]], points_[h_[kCorner[c][2]]],
                 points_[h_[kCorner[c][3]]]) <= 0) { ok = false; break; }
      }
      if (ok) recurse(step + 1, used | (1u << v));
    }
  }
  bool leafOK() const {
    // Rule 2 (boundary faces): a hex face with all 4 vertices on one cube face is a boundary quad.
    for (const auto& face : kFaces) {
      int m = ~0;
      bool allBoundary = true;
      int f[4];
      for (int k = 0; k < 4; k++) {
        f[k] = h_[face[k]];
        if (f[k] >= numBoundary_) { allBoundary = false; break; }
        m &= faceMask_[f[k]];
      }
      if (allBoundary && m && !isQuadVertexSet(f)) return false;
    }
    return samplesOK();
  }

  // Rule 4: det J of the trilinear map > 0 at every grid sample (u,v,w) = (i,j,k)/D.
  // Scaled by D^2 per column; with coordinates <= 36 and D <= 4 all values fit in 64 bits.
  bool samplesOK() const {
    const long long D = sampleDiv_;
    long long e0[4][3], e1[4][3], e2[4][3];
    for (int c = 0; c < 3; c++) {
      long long x[8];
      for (int t = 0; t < 8; t++) x[t] = points_[h_[t]][c];
      e0[0][c] = x[1] - x[0]; e0[1][c] = x[2] - x[3]; e0[2][c] = x[5] - x[4]; e0[3][c] = x[6] - x[7];
      e1[0][c] = x[3] - x[0]; e1[1][c] = x[2] - x[1]; e1[2][c] = x[7] - x[4]; e1[3][c] = x[6] - x[5];
      e2[0][c] = x[4] - x[0]; e2[1][c] = x[5] - x[1]; e2[2][c] = x[7] - x[3]; e2[3][c] = x[6] - x[2];
    }
    for (const auto& s : samples_) {
      const long long u1 = s[0], u0 = D - s[0], v1 = s[1], v0 = D - s[1], w1 = s[2], w0 = D - s[2];
      const long long a[4] = {v0 * w0, v1 * w0, v0 * w1, v1 * w1};
      const long long b[4] = {u0 * w0, u1 * w0, u0 * w1, u1 * w1};
      const long long c4[4] = {u0 * v0, u1 * v0, u0 * v1, u1 * v1};
      long long J[3][3];
      for (int c = 0; c < 3; c++) {
        J[c][0] = e0[0][c] * a[0] + e0[1][c] * a[1] + e0[2][c] * a[2] + e0[3][c] * a[3];
        J[c][1] = e1[0][c] * b[0] + e1[1][c] * b[1] + e1[2][c] * b[2] + e1[3][c] * b[3];
        J[c][2] = e2[0][c] * c4[0] + e2[1][c] * c4[1] + e2[2][c] * c4[2] + e2[3][c] * c4[3];
      }
      const long long d = J[0][0] * (J[1][1] * J[2][2] - J[1][2] * J[2][1]) -
                          J[0][1] * (J[1][0] * J[2][2] - J[1][2] * J[2][0]) +
                          J[0][2] * (J[1][0] * J[2][1] - J[1][1] * J[2][0]);
      if (d <= 0) return false;
    }
    return true;
  }

  int numBoundary_, n_, sampleDiv_;
  std::vector<Point> points_;
  std::vector<int> faceMask_;
  std::vector<uint32_t> allowed_;  // allowed_[a]: labels that may share a hex edge with a
  std::set<uint32_t> quadVertexSets_, boundaryCycles_;
  std::vector<std::array<int, 3>> samples_;
  std::vector<int> cornersAtStep_[8];
  // enumeration state
  Hex h_{};
  std::array<int, 8> fixed_{};
  bool canonical_ = false, stopAtFirst_ = false, found_ = false;
  std::vector<Hex>* out_ = nullptr;
};

constexpr std::array<int, 8> kFree = {-1, -1, -1, -1, -1, -1, -1, -1};

// ---------------------------------------------------------------------------------------------
// filter mode. Necessary condition: every boundary quad q must be a face of some valid hex H
// whose other 5 faces are boundary quads or have a "partner": a valid hex with the reversed
// cycle as an outward face. Partners are found by enumerating hexes on that face (memoized),
// which avoids enumerating all hexes. Weaker than the fixpoint of exact mode, but cheap.
bool passesFilter(Instance& inst, const std::vector<Quad>& quads, int* firstQuad) {
  std::unordered_map<uint32_t, char> partnerMemo;
  auto hexesOnFace = [&](const int* f, bool stopAtFirst, std::vector<Hex>* out) {
    std::array<int, 8> fixed = kFree;  // outward face kFaces[0] = slots (0,3,2,1)
    fixed[0] = f[0]; fixed[3] = f[1]; fixed[2] = f[2]; fixed[1] = f[3];
    inst.enumerate(fixed, false, stopAtFirst, out);
  };
  auto hasPartner = [&](const int* f) {
    const int g[4] = {f[0], f[3], f[2], f[1]};
    const uint32_t key = cycleKey(g);
    auto it = partnerMemo.find(key);
    if (it != partnerMemo.end()) return it->second != 0;
    std::vector<Hex> tmp;
    hexesOnFace(g, true, &tmp);
    return (partnerMemo[key] = !tmp.empty()) != 0;
  };
  const int nq = static_cast<int>(quads.size());
  // Start at the quad that failed last time: neighbouring point sets tend to fail on the same one.
  for (int t = 0; t < nq; t++) {
    const int qi = (*firstQuad + t) % nq;
    const Quad& q = quads[qi];
    bool viable = false;
    for (int o = 0; o < 2 && !viable; o++) {  // both orientations: weaker, hence still sound
      const int f[4] = {q[0], o ? q[3] : q[1], q[2], o ? q[1] : q[3]};
      std::vector<Hex> hexes;
      hexesOnFace(f, false, &hexes);
      for (const Hex& hx : hexes) {
        bool ok = true;
        for (int ff = 1; ff < 6 && ok; ff++) {
          int g[4];
          for (int j = 0; j < 4; j++) g[j] = hx[kFaces[ff][j]];
          if (!inst.isBoundaryCycle(g) && !hasPartner(g)) ok = false;
        }
        if (ok) { viable = true; break; }
      }
    }
    if (!viable) { *firstQuad = qi; return false; }
  }
  return true;
}

int runFilter(const Boundary& b, FILE* sets, int scale) {
  long sets_read = 0, survivors = 0;
  int firstQuad = 0;
  std::vector<Point> interior;
  const auto t0 = std::chrono::steady_clock::now();
  while (readPointSet(sets, &interior)) {
    sets_read++;
    Instance inst(b, interior, scale, 2);  // 3x3x3 samples: weaker than exact mode, still sound
    if (passesFilter(inst, b.quads, &firstQuad)) {
      survivors++;
      std::printf("%zu", interior.size());
      for (const auto& p : interior) std::printf(" %lld %lld %lld", p[0], p[1], p[2]);
      std::printf("\n");
      std::fflush(stdout);
    }
  }
  const double sec = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::fprintf(stderr, "filter: sets %ld survivors %ld time %.1fs\n", sets_read, survivors, sec);
  return 0;
}

// ---------------------------------------------------------------------------------------------
// exact mode: all candidates, face-partner fixpoint, exact-cover DFS.
class MeshSearch {
 public:
  MeshSearch(const std::vector<Hex>& cands, const Instance& inst, const std::vector<Quad>& quads, int maxHex)
      : cands_(cands), quads_(quads), maxHex_(maxHex) {
    // Number the distinct undirected faces; record each candidate's face ids and orientations.
    std::unordered_map<uint32_t, int> faceId, vsetId;
    faceOf_.resize(cands.size());
    sign_.resize(cands.size());
    for (size_t c = 0; c < cands.size(); c++)
      for (int f = 0; f < 6; f++) {
        int seq[4];
        for (int j = 0; j < 4; j++) seq[j] = cands[c][kFaces[f][j]];
        const auto key = undirectedKey(seq);
        auto it = faceId.find(key.first);
        int id;
        if (it == faceId.end()) {
          id = static_cast<int>(faceId.size());
          faceId[key.first] = id;
          isBQ_.push_back(inst.isQuadVertexSet(seq) ? 1 : 0);
          const uint32_t vk = vertexSetKey(seq);
          auto jt = vsetId.find(vk);
          if (jt == vsetId.end()) jt = vsetId.emplace(vk, static_cast<int>(vsetId.size())).first;
          vset_.push_back(jt->second);
        } else {
          id = it->second;
        }
        faceOf_[c][f] = id;
        sign_[c][f] = key.second;
      }
    numFaces_ = static_cast<int>(faceId.size());
    numVsets_ = static_cast<int>(vsetId.size());
    for (const auto& q : quads) {
      auto it = faceId.find(undirectedKey(q.data()).first);
      bqId_.push_back(it == faceId.end() ? -1 : it->second);
    }
  }

  // Face-partner fixpoint: in a conforming mesh every interior face of a hex is the face of
  // exactly one other hex with the same cycle and opposite orientation. Remove candidates with
  // an interior face that no remaining candidate can pair with, until nothing changes.
  // Uses neither the hex count nor which interior points are used.
  int fixpoint() {
    alive_.assign(cands_.size(), 1);
    for (bool changed = true; changed;) {
      changed = false;
      std::vector<int> plus(numFaces_, 0), minus(numFaces_, 0);
      for (size_t c = 0; c < cands_.size(); c++)
        if (alive_[c]) for (int f = 0; f < 6; f++) (sign_[c][f] > 0 ? plus : minus)[faceOf_[c][f]]++;
      for (size_t c = 0; c < cands_.size(); c++) {
        if (!alive_[c]) continue;
        for (int f = 0; f < 6; f++) {
          const int id = faceOf_[c][f];
          if (isBQ_[id]) continue;
          if ((sign_[c][f] > 0 ? minus[id] : plus[id]) == 0) { alive_[c] = 0; changed = true; break; }
        }
      }
    }
    int n = 0;
    for (char a : alive_) n += a;
    return n;
  }

  // Boundary quads with no surviving candidate; > 0 proves that no mesh exists.
  int deadBoundaryQuads() {
    buildLists();
    int dead = 0;
    for (int id : bqId_) if (id < 0 || (onFace_[0][id].empty() && onFace_[1][id].empty())) dead++;
    return dead;
  }

  // Exact cover: every boundary quad used once, every interior face used by exactly two hexes
  // with opposite orientations. Branches on the open face with fewest options.
  void solve() {
    usePlus_.assign(numFaces_, 0); useMinus_.assign(numFaces_, 0); vsetUse_.assign(numVsets_, 0);
    openBQ_ = static_cast<int>(quads_.size());
    nodes_ = 0; numSolutions_ = 0; selected_.clear(); solutions_.clear();
    dfs();
  }

  long long nodes() const { return nodes_; }
  bool aborted() const { return nodes_ > kNodeLimit; }
  int numSolutions() const { return numSolutions_; }
  const std::vector<std::vector<int>>& solutions() const { return solutions_; }

 private:
  static constexpr long long kNodeLimit = 200000000LL;

  void buildLists() {
    onFace_[0].assign(numFaces_, {}); onFace_[1].assign(numFaces_, {});
    maxBQPerHex_ = 0;
    for (size_t c = 0; c < cands_.size(); c++) {
      if (!alive_[c]) continue;
      int nb = 0;
      for (int f = 0; f < 6; f++) {
        onFace_[sign_[c][f] > 0 ? 0 : 1][faceOf_[c][f]].push_back(static_cast<int>(c));
        nb += isBQ_[faceOf_[c][f]];
      }
      maxBQPerHex_ = std::max(maxBQPerHex_, nb);
    }
  }

  bool canAdd(int c) const {
    for (int k = 0; k < 6; k++) {
      const int f = faceOf_[c][k];
      const int used = usePlus_[f] + useMinus_[f];
      if (isBQ_[f]) { if (used > 0) return false; continue; }
      if (sign_[c][k] > 0 ? usePlus_[f] : useMinus_[f]) return false;
      // two different cycles on the same 4 vertices cannot both be faces of a conforming mesh
      if (used == 0 && vsetUse_[vset_[f]] > 0) return false;
    }
    return true;
  }

  void apply(int c, int d) {
    for (int k = 0; k < 6; k++) {
      const int f = faceOf_[c][k];
      const int before = usePlus_[f] + useMinus_[f];
      (sign_[c][k] > 0 ? usePlus_ : useMinus_)[f] += d;
      const int after = usePlus_[f] + useMinus_[f];
      if (isBQ_[f]) openBQ_ -= d;
      if (before == 0 && after > 0) vsetUse_[vset_[f]]++;
      if (before > 0 && after == 0) vsetUse_[vset_[f]]--;
    }
  }

  void dfs() {
    if (++nodes_ > kNodeLimit) return;
    int bestFace = -1, bestSide = 0, bestCount = INT_MAX;
    for (int f = 0; f < numFaces_; f++) {
      int side;  // 0: need a '+' hex, 1: need a '-' hex, 2: boundary quad (either)
      if (isBQ_[f]) { if (usePlus_[f] + useMinus_[f] > 0) continue; side = 2; }
      else if (usePlus_[f] == 1 && useMinus_[f] == 0) side = 1;
      else if (useMinus_[f] == 1 && usePlus_[f] == 0) side = 0;
      else continue;
      int cnt = 0;
      for (int s = 0; s < 2; s++)
        if (side == 2 || side == s) for (int c : onFace_[s][f]) cnt += canAdd(c);
      if (cnt < bestCount) { bestCount = cnt; bestFace = f; bestSide = side; if (cnt == 0) return; }
    }
    if (bestFace < 0) {  // nothing open: a complete mesh
      numSolutions_++;
      if (solutions_.size() < 50) solutions_.push_back(selected_);
      return;
    }
    const int n = static_cast<int>(selected_.size());
    if (n >= maxHex_) return;
    // each further hex closes at most maxBQPerHex_ boundary quads
    if (maxBQPerHex_ > 0 && n + (openBQ_ + maxBQPerHex_ - 1) / maxBQPerHex_ > maxHex_) return;
    std::vector<int> options;
    for (int s = 0; s < 2; s++)
      if (bestSide == 2 || bestSide == s) for (int c : onFace_[s][bestFace]) if (canAdd(c)) options.push_back(c);
    for (int c : options) {
      apply(c, 1); selected_.push_back(c);
      dfs();
      selected_.pop_back(); apply(c, -1);
    }
  }

  const std::vector<Hex>& cands_;
  const std::vector<Quad>& quads_;
  int maxHex_;
  std::vector<std::array<int, 6>> faceOf_, sign_;
  std::vector<char> isBQ_, alive_;
  std::vector<int> vset_, bqId_;
  int numFaces_ = 0, numVsets_ = 0, maxBQPerHex_ = 0, openBQ_ = 0;
  std::vector<std::vector<int>> onFace_[2];
  std::vector<int> usePlus_, useMinus_, vsetUse_, selected_;
  long long nodes_ = 0;
  int numSolutions_ = 0;
  std::vector<std::vector<int>> solutions_;
};

int runExact(const Boundary& b, FILE* sets, int scale, int maxHex, bool cornerOnly) {
  long setNo = 0, withMesh = 0, aborted = 0;
  std::vector<Point> interior;
  while (readPointSet(sets, &interior)) {
    setNo++;
    Instance inst(b, interior, scale, cornerOnly ? 0 : 4);  // 5x5x5 samples
    std::vector<Hex> cands;
    inst.enumerate(kFree, true, false, &cands);
    MeshSearch search(cands, inst, b.quads, maxHex);
    const int alive = search.fixpoint();
    const int deadBQ = search.deadBoundaryQuads();
    if (deadBQ == 0) search.solve();
    std::printf("set %ld: pts", setNo);
    for (const auto& p : interior) std::printf(" (%lld,%lld,%lld)", p[0], p[1], p[2]);
    std::printf(" cands %zu alive %d deadBQ %d nodes %lld sols %d%s\n", cands.size(), alive, deadBQ,
                search.nodes(), search.numSolutions(), search.aborted() ? " ABORTED" : "");
    int shown = 0;
    for (const auto& sol : search.solutions()) {
      if (++shown > 5) break;
      std::printf("SOL %zu hexes:", sol.size());
      for (int c : sol) {
        std::printf(" [");
        for (int j = 0; j < 8; j++) std::printf("%d%s", cands[c][j], j < 7 ? "," : "]");
      }
      std::printf("\n");
    }
    std::fflush(stdout);
    withMesh += search.numSolutions() > 0;
    aborted += search.aborted();
  }
  std::printf("SUMMARY sets %ld with_mesh %ld aborted %ld\n", setNo, withMesh, aborted);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::string mode = argc > 1 ? argv[1] : "";
  if (!((mode == "exact" && argc >= 6) || (mode == "filter" && argc == 5))) {
    std::fprintf(stderr,
                 "usage: %s exact GEOM SETS SCALE MAXHEX [--corner-only]\n"
                 "       %s filter GEOM SETS SCALE\n", argv[0], argv[0]);
    return 2;
  }
  const int scale = std::atoi(argv[4]);
  if (scale < 1 || scale > 12) { std::fprintf(stderr, "scale must be 1..12 (64-bit det bound)\n"); return 2; }
  const Boundary b = readBoundary(argv[2], scale);
  FILE* sets = std::fopen(argv[3], "r");
  if (!sets) { std::fprintf(stderr, "cannot open %s\n", argv[3]); return 1; }
  if (mode == "filter") return runFilter(b, sets, scale);
  const bool cornerOnly = argc > 6 && std::strcmp(argv[6], "--corner-only") == 0;
  return runExact(b, sets, scale, std::atoi(argv[5]), cornerOnly);
}
