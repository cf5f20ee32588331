// Design measurement behind docs/performance.md "The friction factor's ordering" (target
// tv_orderings, built only where libsuitesparse-dev is installed: the project does not otherwise
// use CHOLMOD):
//   python3 tests/bench/orderings/cell_matrix.py /tmp/perf/v8000.obj /tmp/S8000.txt
//   build/tv_orderings /tmp/S8000.txt
// On S (cell 0 pinned, as the solver pins one cell per tissue): per fill-reducing ordering
// (CHOLMOD's AMD, METIS, NESDIS) the factor's nonzeros and flops and the CPU time of Eigen's
// SimplicialLDLT (the project's factorisation) in that order; then in the AMD order CHOLMOD's
// own simplicial and supernodal LDL^T (with Debian's BLAS) against Eigen's.
#include <cholmod.h>

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCholesky>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <vector>

namespace {
double cpu() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}
using Ldlt = Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Upper, Eigen::NaturalOrdering<int>>;
cholmod_sparse view(Eigen::SparseMatrix<double>& U) {  // upper triangle, stype 1
  cholmod_sparse A{};
  A.nrow = A.ncol = U.rows();
  A.nzmax = U.nonZeros();
  A.p = U.outerIndexPtr();
  A.i = U.innerIndexPtr();
  A.x = U.valuePtr();
  A.stype = 1;
  A.itype = CHOLMOD_INT;
  A.xtype = CHOLMOD_REAL;
  A.dtype = CHOLMOD_DOUBLE;
  A.sorted = A.packed = 1;
  return A;
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) return std::fprintf(stderr, "usage: orderings S.txt\n"), 2;
  std::ifstream f(argv[1]);
  int n;
  long m;
  f >> n >> m;
  std::vector<Eigen::Triplet<double>> T;
  for (long k = 0; k < m; ++k) {
    int a, b;
    double x;
    f >> a >> b >> x;
    if (a == 0 || b == 0) {
      if (a == b) T.emplace_back(0, 0, 1.0);
      continue;
    }
    T.emplace_back(a, b, x);
  }
  Eigen::SparseMatrix<double> S(n, n);
  S.setFromTriplets(T.begin(), T.end());
  Eigen::SparseMatrix<double> Su = S.triangularView<Eigen::Upper>();
  cholmod_common c;
  cholmod_start(&c);
  const int R = 30;
  const char* names[] = {"AMD", "METIS", "NESDIS"};
  const int ords[] = {CHOLMOD_AMD, CHOLMOD_METIS, CHOLMOD_NESDIS};
  Eigen::SparseMatrix<double> amd_upper;
  for (int o = 0; o < 3; ++o) {
    cholmod_sparse A = view(Su);
    c.nmethods = 1;
    c.method[0].ordering = ords[o];
    c.postorder = 1;
    c.supernodal = CHOLMOD_SIMPLICIAL;
    cholmod_factor* L = cholmod_analyze(&A, &c);
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> P(n);
    for (int i = 0; i < n; ++i) P.indices()[static_cast<int*>(L->Perm)[i]] = i;
    Eigen::SparseMatrix<double> Sp(n, n);
    Sp = S.twistedBy(P);
    Eigen::SparseMatrix<double> Spu = Sp.triangularView<Eigen::Upper>();
    Ldlt ldlt;
    ldlt.analyzePattern(Spu);
    const double t0 = cpu();
    for (int r = 0; r < R; ++r) ldlt.factorize(Spu);
    std::printf("%-6s nnz(L) %8.0f  flops %.3g  Eigen LDL^T in this order %.2f ms\n", names[o], c.lnz, c.fl,
                (cpu() - t0) / R * 1e3);
    cholmod_free_factor(&L, &c);
    if (o == 0) amd_upper = Spu;
  }
  // CHOLMOD's own factorisations in the AMD order (natural order of the permuted matrix)
  Ldlt ldlt;
  ldlt.analyzePattern(amd_upper);
  double t0 = cpu();
  for (int r = 0; r < R; ++r) ldlt.factorize(amd_upper);
  std::printf("AMD order: Eigen simplicial %.2f ms", (cpu() - t0) / R * 1e3);
  for (int mode = 0; mode < 2; ++mode) {
    cholmod_sparse A = view(amd_upper);
    c.nmethods = 1;
    c.method[0].ordering = CHOLMOD_NATURAL;
    c.postorder = 0;
    c.supernodal = mode ? CHOLMOD_SUPERNODAL : CHOLMOD_SIMPLICIAL;
    c.final_ll = 0;
    cholmod_factor* L = cholmod_analyze(&A, &c);
    t0 = cpu();
    for (int r = 0; r < R; ++r) cholmod_factorize(&A, L, &c);
    std::printf(", CHOLMOD %s %.2f ms", mode ? "supernodal" : "simplicial", (cpu() - t0) / R * 1e3);
    cholmod_free_factor(&L, &c);
  }
  std::printf("\n");
  cholmod_finish(&c);
}
