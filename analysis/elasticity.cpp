#include "grainstate/analysis/elasticity.hpp"

#include <Eigen/Dense>
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#ifdef GS_HAVE_CHOLMOD
#include <Eigen/CholmodSupport>
#endif
#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "grainstate/analysis/coordination.hpp"
#include "grainstate/kernels/contact_formulas.hpp"
#include "grainstate/analysis/measurements.hpp"

namespace gs::analysis {
namespace {

using Mat3 = Eigen::Matrix3d;
using Vec3e = Eigen::Vector3d;

Vec3e to_eigen(const Vec3d& v) { return {v[0], v[1], v[2]}; }

// (E r) as a linear map of the Voigt strain (engineering shears): 3 x 6.
Eigen::Matrix<double, 3, 6> affine_map(const Vec3e& r) {
  Eigen::Matrix<double, 3, 6> a = Eigen::Matrix<double, 3, 6>::Zero();
  a(0, 0) = r(0), a(0, 4) = 0.5 * r(2), a(0, 5) = 0.5 * r(1);
  a(1, 1) = r(1), a(1, 3) = 0.5 * r(2), a(1, 5) = 0.5 * r(0);
  a(2, 2) = r(2), a(2, 3) = 0.5 * r(1), a(2, 4) = 0.5 * r(0);
  return a;
}

Mat3 cross_matrix(const Vec3e& n) {  // N v = n x v
  Mat3 m;
  m << 0, -n(2), n(1), n(2), 0, -n(0), -n(1), n(0), 0;
  return m;
}

Voigt6 to_voigt6(const Eigen::Matrix<double, 6, 6>& m) {
  Voigt6 c{};
  for (int a = 0; a < 6; ++a)
    for (int b = 0; b < 6; ++b) c[a][b] = m(a, b);
  return c;
}

}  // namespace

double bulk_of(const Voigt6& c) {
  double s = 0;
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) s += c[a][b];
  return s / 9.0;
}

double shear_of(const Voigt6& c) {
  const double diag = c[0][0] + c[1][1] + c[2][2];
  const double off = c[0][1] + c[0][2] + c[1][2];
  const double shear = c[3][3] + c[4][4] + c[5][5];
  return (diag - off + 3.0 * shear) / 15.0;
}

ElasticModuli elastic_moduli(const Snapshot& s, const StiffnessOptions& opt) {
  return elastic_moduli(s, opt, measure(s, opt.min_contacts));
}

namespace {

// The stiffness matrix of the backbone in blocks: Hqq (particle unknowns, as triplets), Hqe (particles x
// strain), Hee (strain x strain). m unknowns per particle: u (and, tangential, phi scaled by a_ref).
struct Assembly {
  int m = 3;
  std::vector<int> index;  // particle -> backbone index, -1 for rattlers
  std::vector<Eigen::Triplet<double>> hqq;
  Eigen::MatrixXd hqe;
  Eigen::Matrix<double, 6, 6> hee = Eigen::Matrix<double, 6, 6>::Zero();
};

// One contact's stiffness H on its local unknowns [u_i, (phi_i), u_j, (phi_j), e], added into the blocks.
// G maps them to the relative displacement, T to the tangential one at the contact point.
void add_contact(const Snapshot& s, const Contact& k, const StiffnessOptions& opt, double a_ref, Assembly& as,
                 ElasticModuli& out) {
  const auto& p = s.state.particles;
  const int m = as.m;
  const int nl = 2 * m + 6;
  const double e_star = contact::effective_young(opt.material);
  const double g_star = contact::effective_shear(opt.material);
  const Mat3 I3 = Mat3::Identity();
  Eigen::MatrixXd G(3, nl), T(3, nl), H(nl, nl);
  const Vec3e r = to_eigen(k.branch);
  const double d = r.norm();
  const Vec3e nrm = r / d;
  const Mat3 P = I3 - nrm * nrm.transpose();
  const double ri = p.radius[k.i], rj = p.radius[k.j];
  const double root = std::sqrt(contact::reduced(ri, rj) * k.overlap);
  const double kn = contact::hertz_stiffness(e_star, root);
  double kt = opt.tangential ? contact::mindlin_stiffness(g_star, root) : 0.0;
  if (k.sliding && opt.sliding == StiffnessOptions::Sliding::Free) {
    kt = 0.0;
    ++out.sliding_free;
  }
  const double fn = contact::hertz_force(e_star, root, k.overlap);
  const auto A = affine_map(r);

  G.setZero();
  G.block<3, 3>(0, 0) = -I3;
  G.block<3, 3>(0, m) = I3;
  G.block<3, 6>(0, 2 * m) = A;
  H.noalias() = kn * (G.transpose() * nrm) * (nrm.transpose() * G);
  if (opt.tangential) {
    const Mat3 N = cross_matrix(nrm);
    T.noalias() = P * G;
    T.block<3, 3>(0, 3) = (ri / a_ref) * N;
    T.block<3, 3>(0, m + 3) = (rj / a_ref) * N;
    H.noalias() += kt * T.transpose() * T;
  }
  if (opt.prestress) H.noalias() -= (fn / d) * G.transpose() * P * G;

  const int base[2] = {as.index[k.i] * m, as.index[k.j] * m};
  for (int bi = 0; bi < 2; ++bi) {
    for (int bj = 0; bj < 2; ++bj)
      for (int x = 0; x < m; ++x)
        for (int y = 0; y < m; ++y) {
          const double v = H(bi * m + x, bj * m + y);
          if (v != 0.0) as.hqq.emplace_back(base[bi] + x, base[bj] + y, v);
        }
    for (int x = 0; x < m; ++x) as.hqe.row(base[bi] + x) += H.block(bi * m + x, 2 * m, 1, 6);
  }
  as.hee += H.block<6, 6>(2 * m, 2 * m);
  ++out.contacts;
}

#ifdef GS_HAVE_CHOLMOD
// CHOLMOD's supernodal Cholesky, with its factor's pivots: the squares of L's diagonal.
struct PivotedLLT : Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>> {
  explicit PivotedLLT(const Eigen::SparseMatrix<double>& a) : Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>>(a) {}
  std::vector<double> pivots() const {
    const cholmod_factor* f = m_cholmodFactor;
    if (f == nullptr || f->xtype != CHOLMOD_REAL) return {};
    return f->itype == CHOLMOD_LONG ? pivots_of<SuiteSparse_long>(*f) : pivots_of<int>(*f);
  }

 private:
  // The factor's index arrays hold Index (int or SuiteSparse_long, as CHOLMOD chose).
  template <class Index>
  static std::vector<double> pivots_of(const cholmod_factor& f) {
    std::vector<double> d;
    const auto* x = static_cast<const double*>(f.x);
    const auto at = [](const void* a, std::size_t k) { return static_cast<long>(static_cast<const Index*>(a)[k]); };
    if (f.is_super) {  // supernode s: columns super[s] ..; its block of nrow rows, column-major, from px[s]
      for (std::size_t sn = 0; sn < f.nsuper; ++sn) {
        const long cols = at(f.super, sn + 1) - at(f.super, sn), rows = at(f.pi, sn + 1) - at(f.pi, sn);
        for (long j = 0; j < cols; ++j) d.push_back(x[at(f.px, sn) + j * rows + j] * x[at(f.px, sn) + j * rows + j]);
      }
    } else {  // simplicial LL^T: each column's first entry is its diagonal
      for (std::size_t j = 0; j < f.n; ++j) d.push_back(x[at(f.p, j)] * x[at(f.p, j)]);
    }
    return d;
  }
};
#endif

// The pivots below 1e-8 x the mean diagonal, less the three rigid translations: the network's mechanisms.
int mechanisms_of(const std::vector<double>& pivots, double mean_diag) {
  int small = 0;
  for (double d : pivots)
    if (d >= -1e-8 * mean_diag && d < 1e-8 * mean_diag) ++small;
  return std::max(0, small - 3);
}

// C += Hqe^T X with Hqq X = -Hqe: the strain-strain stiffness the relaxed particle unknowns remove from Hee.
// Records the solver, the negative pivots (LDL^T) and the mechanisms (zero pivots less the three translations;
// a mechanism's pivot is the regularisation, 1e-10 x the mean diagonal, in either factorisation).
void add_relaxation(const Eigen::SparseMatrix<double>& Hqq, const Eigen::MatrixXd& Hqe, const StiffnessOptions& opt,
                    double mean_diag, Eigen::Matrix<double, 6, 6>& C, ElasticModuli& out) {
  const int nq = static_cast<int>(Hqq.rows());
  Eigen::MatrixXd X;
  bool solved = false;
#ifdef GS_HAVE_CHOLMOD
  if (opt.solver == StiffnessOptions::Solver::Auto) {
    // supernodal Cholesky: fails (not positive definite) when prestress destabilises the network
    PivotedLLT llt(Hqq);
    if (llt.info() == Eigen::Success) {
      X = llt.solve(-Hqe);
      solved = llt.info() == Eigen::Success;
      out.solver = "cholmod-supernodal-llt";
      out.mechanisms = mechanisms_of(llt.pivots(), mean_diag);
    }
  }
#endif
  if (!solved) {
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(Hqq);
    if (ldlt.info() != Eigen::Success)
      throw std::runtime_error("elastic_moduli: the stiffness matrix could not be factorised");
    const Eigen::VectorXd D = ldlt.vectorD();
    for (int q = 0; q < nq; ++q)
      if (D(q) < -1e-8 * mean_diag) ++out.negative_pivots;
    out.mechanisms = mechanisms_of(std::vector<double>(D.data(), D.data() + nq), mean_diag);
    X = ldlt.solve(-Hqe);
    if (ldlt.info() != Eigen::Success) throw std::runtime_error("elastic_moduli: the solve failed");
    out.solver = "eigen-simplicial-ldlt";
  }
  C += Hqe.transpose() * X;
}

// The moduli and wave speeds of the relaxed (C) and affine (Ca) stiffness tensors.
void fill_moduli(const Eigen::Matrix<double, 6, 6>& C, const Eigen::Matrix<double, 6, 6>& Ca, ElasticModuli& out) {
  out.stiffness = to_voigt6(C);
  out.affine = to_voigt6(Ca);
  out.bulk_modulus = bulk_of(out.stiffness);
  out.shear_modulus = shear_of(out.stiffness);
  out.c11 = out.stiffness[0][0];
  out.c33 = out.stiffness[2][2];
  out.bulk_voigt = bulk_of(out.affine);
  out.shear_voigt = shear_of(out.affine);
  const double m_p = out.bulk_modulus + 4.0 / 3.0 * out.shear_modulus;
  out.v_p = m_p > 0 ? std::sqrt(m_p / out.density) : 0.0;
  out.v_s = out.shear_modulus > 0 ? std::sqrt(out.shear_modulus / out.density) : 0.0;
}

}  // namespace

ElasticModuli elastic_moduli(const Snapshot& s, const StiffnessOptions& opt, const Measurements& meas) {
  const auto t0 = std::chrono::steady_clock::now();
  const auto& p = s.state.particles;
  const int n = static_cast<int>(p.size());
  if (n == 0) throw std::invalid_argument("elastic_moduli: the state has no particles");
  const double V = s.state.cell.volume();
  const Backbone& bb = meas.backbone;

  ElasticModuli out;
  out.particles = n;
  out.bulk_reuss = meas.bulk_reuss;
  double mass = 0;
  for (double m : p.mass) mass += m;
  out.density = mass / V;

  Assembly as;
  as.m = opt.tangential ? 6 : 3;  // unknowns per particle
  const int m = as.m;
  as.index.assign(n, -1);
  int nb = 0;
  for (int i = 0; i < n; ++i)
    if (!bb.rattler[i]) as.index[i] = nb++;
  out.backbone_particles = nb;
  const int nq = nb * m;
  out.unknowns = nq;

  as.hqq.reserve(static_cast<std::size_t>(bb.backbone_contacts) * 4 * m * m + nq);
  as.hqe = Eigen::MatrixXd::Zero(nq, 6);
  for (std::size_t c = 0; c < s.contacts.size(); ++c)
    if (bb.active_contact[c]) add_contact(s, s.contacts[c], opt, meas.mean_diameter, as, out);

  double mean_diag = 0;
  for (const auto& t : as.hqq)
    if (t.row() == t.col()) mean_diag += t.value();
  mean_diag = nq > 0 && mean_diag > 0 ? mean_diag / nq : 1.0;
  for (int q = 0; q < nq; ++q) as.hqq.emplace_back(q, q, 1e-10 * mean_diag);
  Eigen::SparseMatrix<double> Hqq(nq, nq);
  Hqq.setFromTriplets(as.hqq.begin(), as.hqq.end());

  Eigen::Matrix<double, 6, 6> C = as.hee;
  if (nq > 0) add_relaxation(Hqq, as.hqe, opt, mean_diag, C, out);
  C = (0.5 / V) * (C + C.transpose()).eval();
  const Eigen::Matrix<double, 6, 6> Ca = 0.5 * (as.hee + as.hee.transpose()) / V;
  fill_moduli(C, Ca, out);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace gs::analysis
