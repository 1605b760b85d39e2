#pragma once
// Self-contact between the skins of the body's segments (MODEL.md §2, item 3): where a face
// centroid of one skin lies inside another segment's closed skin, by δ > 0, the face feels the
// penalty pressure p = E_body·δ·(1 + d_body·δ̇)₊ (Hunt-Crossley: zero at first touch, never
// pulling). Segments joined by a joint, and pairs excluded by the model, do not collide.
//
// Built once, per skin: a signed distance grid of the closed mesh in the segment frame
// (`SdfGrid`: exact point-triangle distances within one cell of the surface, closest
// triangles propagated over the box by fast sweeping, sign by ray-crossing parity along x, as
// R. Bridson's makelevelset3 / SDFGen), queried by Catmull-Rom tricubic interpolation near the
// surface (C¹) and trilinear away from it, with the interpolant's exact gradient. Per evaluation (const, allocation-free; scratch from the caller): a broad phase
// over the segments' boxes in ground (candidate pairs), then per candidate pair (A, B) both
// directions: every face centroid of A inside B's box is looked up in B's grid, and the other
// way round.
//
// Forces: the face of A at centroid c (ground) with depth δ = −φ_B(c) gets the force
// f = ½·p·A·∇φ_B (the grid's gradient, in ground; |∇φ| ≈ 1) on A at c, and −f on B at the same
// point c, so each pair's net force and torque vanish to rounding. The contact patch is seen
// from both skins (A's faces in B and B's faces in A), each carrying half of the interface
// force, so the pair's force is the mean of the two skins' pressure integrals (≈ ∫p dA once).
// Along ∇φ_B the elastic part is the gradient of U = ¼·E·A·δ² per face and direction: exactly
// conservative; the damping part only dissipates (docs/choices.md).
//
// Plain data, Eigen; no Simbody, CVODE or dynamics/ type.

#include <cstddef>
#include <utility>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "contact/pressure_field.h"
#include "contact/skin.h"

namespace fetalsim::contact {

/// Signed distance to a closed triangle mesh on a regular grid (negative inside), in the mesh's
/// frame: nodes at origin + (i, j, k)·h, i fastest. Each node also keeps its closest triangle.
class SdfGrid {
 public:
  SdfGrid() = default;
  /// Build for `mesh` (closed, outward) over its bounding box enlarged by `margin` (m) on every
  /// side, with node spacing `h` (m). @throws std::invalid_argument if h ≤ 0, margin < 0,
  /// the mesh has no triangles or the grid would exceed 64 million nodes.
  SdfGrid(const SkinMesh& mesh, double h, double margin);

  /// φ at p (mesh frame) and its gradient (exact for the interpolant) into grad[3]: trilinear
  /// interpolation of the nodes where that is above half a spacing, Catmull-Rom tricubic (C¹)
  /// below, near and inside the surface, so that the gradient does not jump at cell faces where
  /// contact acts. Outside the grid's box returns +infinity (grad untouched).
  /// If tri is not null, the closest triangle at the nearest node.
  double query(const double* p, double* grad, int* tri = nullptr) const;
  /// As query(), for a caller that uses grad and tri only near the surface: where the trilinear
  /// value exceeds half a spacing (no contact) it returns that value alone, grad and tri left
  /// untouched; elsewhere it returns and writes what query() does, bit for bit.
  double queryNear(const double* p, double* grad, int* tri = nullptr) const;

  const Eigen::Vector3d& origin() const { return origin_; }
  double spacing() const { return h_; }
  int ni() const { return ni_; }
  int nj() const { return nj_; }
  int nk() const { return nk_; }
  /// Node value and closest triangle (for tests).
  double node(int i, int j, int k) const { return phi_[index(i, j, k)]; }
  int nodeTriangle(int i, int j, int k) const { return tri_[index(i, j, k)]; }

 private:
  template <bool kFarGradient>
  double lookup(const double* p, double* grad, int* tri) const;
  std::size_t index(int i, int j, int k) const {
    return static_cast<std::size_t>(i) + static_cast<std::size_t>(ni_) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(nj_) * k);
  }
  Eigen::Vector3d origin_ = Eigen::Vector3d::Zero();
  double h_ = 0, inv_h_ = 0;
  int ni_ = 0, nj_ = 0, nk_ = 0;
  std::vector<float> phi_;
  std::vector<int> tri_;
};

/// The arithmetic of SdfGrid's tricubic lookup in the cells whose 4 × 4 × 4 nodes lie inside
/// the grid. Every kernel gives the same value and gradient bit for bit (the same products and
/// sums in the same order, no fused multiply-add); they differ in speed alone. The process
/// starts with the fastest this CPU has (avx, else sse2).
enum class TricubicKernel { scalar, sse2, avx };
TricubicKernel tricubicKernel();
/// For tests and benchmarks: use kernel k from now on, in every grid. Returns false, and
/// changes nothing, if this build or CPU lacks it. Not thread-safe against running lookups.
bool setTricubicKernel(TricubicKernel k);

/// Distance from p to the triangle (a, b, c) (Ericson 2005, §5.1.5).
double pointTriangleDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                             const Eigen::Vector3d& c);

struct SelfContactParams {
  double stiffness = 2e6;  ///< E_body, Pa/m
  double damping = 0.5;    ///< d_body, s/m
};

/// Per-evaluation scratch, sized by SelfContact::makeScratch(): each part's box in ground, the
/// candidate pairs of the broad phase, and the faces the last evaluation wrote into its
/// outputs (so that the next one resets those alone).
struct SelfContactScratch {
  std::vector<double> box_W;  ///< per part: min xyz, max xyz (ground)
  std::vector<int> pairs;     ///< candidate pairs: part a, part b
  std::vector<int> pair_index;  ///< per candidate pair: its index in SelfContact::allowedPairs()
  std::size_t candidates = 0;
  /// The narrow phase's geometry of the last evaluation, per direction of each allowed pair
  /// (2k: a in b, 2k + 1: b in a): the two parts' poses it was computed at, and the faces found
  /// inside with their depth, gradient and triangle. An evaluation at the same two poses, bit
  /// for bit, replays it and computes only what depends on the velocities: the finite-difference
  /// columns of a Newton Jacobian move few segments, or none (the speeds' columns). The faces
  /// live in two pools, the last evaluation's and the one being written (a pair found again is
  /// copied across); a pool that would overflow leaves its pair uncached. Nothing allocates.
  struct InsideFace {
    std::uint32_t f;  ///< place in the point set's cluster order
    std::int32_t tri;
    double phi, g[3];
  };
  struct PairGeometry {
    double pose[24];        ///< R_WB and p_WB of both parts
    std::uint64_t epoch = 0;  ///< the evaluation that wrote it (0: never)
    std::size_t begin = 0, count = 0, tested = 0, in_box = 0;
  };
  std::vector<PairGeometry> geometry;
  std::vector<InsideFace> pool[2];
  std::size_t pool_used[2] = {0, 0};
  int pool_last = 0;        ///< the pool the last evaluation wrote (its entries' epoch: `epoch`)
  std::uint64_t epoch = 0;  ///< evaluations of calcDepths so far
  std::vector<std::size_t> touched;  ///< faces with p_self > 0 at the last calcDepths (capacity: all faces)
  std::size_t n_touched = 0;
  const double* last_p_self = nullptr;  ///< the outputs of the last calcDepths (null: none yet)
  std::vector<unsigned char> probe_cluster_on;  ///< calcProbes: per cluster of probes, whether it is computed
};

/// Where one evaluation writes, all indexed by global face (faces numbered part after part, as
/// PressureField): p_self (Pa) and, per face, the other segment (−1: none) and the region of
/// the other skin at the contact point (an index into that skin's SkinMesh::regions; −1: none).
/// part_force: 6 per part (torque about the segment origin, force; ground), ADDED to.
struct SelfContactOutput {
  double* p_self = nullptr;
  int* other_segment = nullptr;
  int* other_region = nullptr;
  double* part_force = nullptr;
};

/// Points of one skin part grouped for the narrow phase: clusters of at most 32 nearby points
/// (recursive median splits, built once), each with the box of its points (centre, half
/// extents, half diagonal) and its range in the set's cluster order; per point its coordinates
/// and weight (rows x, y, z, w, each `size` long, segment frame; w is the face area for faces,
/// 0 for probes) and its index in the caller's numbering.
struct ContactPointSet {
  struct Cluster {
    double c[3], e[3], radius;
    std::size_t begin, end;
  };
  std::size_t size = 0;
  std::vector<double> rows;
  std::vector<std::size_t> index;  ///< cluster order -> the caller's index
  std::vector<Cluster> clusters;
  double box_c[3] = {0, 0, 0}, box_e[3] = {0, 0, 0};  ///< the box of all the points (centre, half extents)
  /// Built from the points' positions and weights (segment frame).
  ContactPointSet(const std::vector<Eigen::Vector3d>& x, const std::vector<double>& w);
  ContactPointSet() = default;
};

/// Per-evaluation totals.
struct SelfContactTotals {
  double force = 0;   ///< Σ over faces of p_self·A, N
  double energy = 0;  ///< elastic potential Σ ¼·E·A·δ² over faces and directions, J
  std::size_t faces = 0;  ///< faces in contact (p_self > 0)
  std::size_t tested = 0, in_box = 0;  ///< faces transformed, and looked up in the other skin's grid
};

class SelfContact {
 public:
  /// parts: the skins in part order (closed meshes, segment frame); segments: each part's
  /// segment index (reported as the other segment); ignore: segment pairs that never collide
  /// (joined, excluded). grid: SDF node spacing (m), margin: grid box beyond each skin (m).
  /// probes: optional probe points (the tactile points), one list per part in its segment
  /// frame, numbered part after part, for calcProbes; the broad phase's boxes hold them too.
  /// surfaces: optional, per part the closed mesh whose signed distance the grid holds (a finer
  /// mesh of the same skin, so that the depth is measured to a surface closer to the smooth
  /// one); by default the part's own mesh.
  /// @throws std::invalid_argument as SdfGrid, or if the sizes disagree.
  SelfContact(const std::vector<const SkinMesh*>& parts, const std::vector<int>& segments,
              const std::vector<std::pair<int, int>>& ignore, double grid, double margin,
              const std::vector<std::vector<Eigen::Vector3d>>& probes = {},
              const std::vector<const SkinMesh*>& surfaces = {});

  std::size_t parts() const { return parts_.size(); }
  std::size_t faces() const { return faces_; }
  /// Part pairs the broad phase tests (all pairs minus the ignored ones), a < b.
  const std::vector<std::pair<int, int>>& allowedPairs() const { return allowed_; }
  const SdfGrid& grid(std::size_t part) const { return parts_[part].sdf; }

  SelfContactScratch makeScratch() const;

  /// Broad phase: the allowed pairs whose boxes (each skin's bounding box, turned into ground)
  /// overlap, into s.pairs / s.candidates. motion: one per part.
  void findCandidates(const PartMotion* motion, SelfContactScratch& s) const;
  /// Narrow phase over s's candidate pairs: zeroes and fills out's per-face arrays and adds the
  /// forces to out.part_force. Given the same outputs as at the scratch's last call (the same
  /// p_self pointer), holding what that call wrote, it resets only the faces that call touched;
  /// other outputs are reset whole.
  ///
  /// linearised: a Newton Jacobian's column, an evaluation a difference-quotient increment away
  /// from the scratch's last ordinary call (the base). Per candidate pair computed at the base,
  /// the faces inside there keep their gradient g and triangle, and their depth moves to first
  /// order with the pose, φ = φ_base + g·(x − x_base) in the other skin's frame; the pressure
  /// law and the forces follow as in an ordinary call. No grid lookup, and the base's geometry
  /// is left as it was (the next ordinary call replays or recomputes as it would have). What it
  /// leaves out: faces that enter or leave contact within the increment, and the turn of g
  /// (the surface's curvature: relative δ/ρ of a column, δ the depth, ρ the curvature radius).
  /// A pair not computed at the base (a new candidate) is computed in full.
  SelfContactTotals calcDepths(const PartMotion* motion, const SelfContactParams& p, SelfContactScratch& s,
                               const SelfContactOutput& out, bool linearised = false) const;
  /// Faces touched by the last calcDepths with scratch s (p_self > 0 there, 0 elsewhere).
  static const std::size_t* touchedFaces(const SelfContactScratch& s, std::size_t* n) {
    *n = s.n_touched;
    return s.touched.data();
  }
  /// The probe points given to the constructor.
  std::size_t probes() const { return probes_; }
  /// The self-contact pressure at each probe point: p_self[i] = Σ over the candidate pairs and
  /// both directions of E_body·δ·(1 + d_body·δ̇)₊ for the point inside the other skin (δ = −φ at
  /// the point, δ̇ from both segments' velocities there): the law and arithmetic a face centroid
  /// at the same point gets in calcDepths, bit for bit. Broad-phase scratch from s (its boxes
  /// and pairs only; calcDepths' reset bookkeeping is not touched). parts (optional, one flag
  /// per part): only the probes of the parts flagged are computed, the others' p_self are 0.
  /// probes (optional, one flag per probe): of those, only the flagged probes are sure to be
  /// computed (with the others of their clusters); the rest may be 0.
  void calcProbes(const PartMotion* motion, const SelfContactParams& p, SelfContactScratch& s, double* p_self,
                  const unsigned char* parts = nullptr, const unsigned char* probes = nullptr) const;
  /// Both.
  SelfContactTotals calc(const PartMotion* motion, const SelfContactParams& p, SelfContactScratch& s,
                         const SelfContactOutput& out, bool linearised = false) const {
    findCandidates(motion, s);
    return calcDepths(motion, p, s, out, linearised);
  }

 private:
  struct Part {
    SdfGrid sdf;
    int segment = 0;
    std::size_t first_face = 0;
    ContactPointSet faces;         // the face centroids and areas (index: the part's triangle)
    ContactPointSet probes;        // the probe points (index: the caller's numbering)
    std::size_t first_probe_cluster = 0;  // its clusters' place in the numbering over all parts
    std::vector<int> face_region;  // per triangle of the grid's mesh: region index (of the part's mesh)
    Eigen::Vector3d box_lo, box_hi, box_c, box_e;  // the skin's bounding box (segment frame)
  };
  // B's frame from A's (R_BA row-major, t_BA), and whether the box of S (on A), seen in B's
  // frame, overlaps B's box.
  static bool relativePose(const ContactPointSet& S, const Part& B, const PartMotion& ma, const PartMotion& mb,
                           double* R, double* t);
  // R_BA = R_Bᵀ·R_A (row-major) and t_BA = R_Bᵀ·(p_A − p_B).
  static void relativeTransform(const double* RA, const double* pA, const double* RB, const double* pB, double* R,
                                double* t);
  // The points of S (riding part a) inside part b: per such point with pressure p ≥ 0 (or any
  // point inside, for the energy) visit(f, delta, p, gw, rA, rB, tri) with f its place in S's
  // cluster order, the gradient gw (ground), its offsets from both segments' origins (ground)
  // and B's closest triangle; counters (optional) count the points transformed and looked up.
  // cluster_on (optional): per cluster of S, whether it is visited.
  template <class Visit>
  void narrowPhase(const ContactPointSet& S, std::size_t a, std::size_t b, const PartMotion* motion,
                   const SelfContactParams& p, SelfContactTotals* counters, Visit&& visit,
                   const unsigned char* cluster_on = nullptr) const;
  // The geometric half of narrowPhase: inside(f, phi, g, tri) for each point of S inside b
  // (g in b's frame).
  template <class Inside>
  void insidePoints(const ContactPointSet& S, std::size_t a, std::size_t b, const PartMotion* motion,
                    SelfContactTotals* counters, Inside&& inside, const unsigned char* cluster_on = nullptr) const;
  // Its other half for one point: the velocities, the pressure law and visit.
  template <class Visit>
  static void contactAt(const ContactPointSet& S, std::size_t f, double phi, const double* g, int tri,
                        const PartMotion& ma, const PartMotion& mb, const SelfContactParams& prm, Visit&& visit);
  // Faces of part a inside part b: adds into out and the totals.
  void oneWay(std::size_t a, std::size_t b, const PartMotion* motion, const SelfContactParams& p,
              const SelfContactOutput& out, SelfContactTotals& tot, SelfContactScratch& s,
              SelfContactScratch::PairGeometry& cache, bool linearised) const;

  std::vector<Part> parts_;
  std::vector<std::pair<int, int>> allowed_;
  std::size_t faces_ = 0, probes_ = 0;
  std::size_t probe_clusters_ = 0;            // over all parts' probe sets
  std::vector<std::uint32_t> probe_cluster_;  // per probe (the caller's numbering): its cluster in that numbering
};

}  // namespace fetalsim::contact
