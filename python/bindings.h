// Shared by the files of turingvertex._core (bindings.cpp, simulation.cpp): the Python-side
// tissue and the array conversions.
#pragma once
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "geometry/geometry.h"
#include "geometry/io.h"
#include "geometry/tissue.h"

namespace tv::python {

namespace py = pybind11;

// A tissue as Python sees it: the library's Tissue (network, positions, compiled form, cell
// state), the per-cell fields its file carried, and where it came from. Immutable from Python
// (every array handed out is a copy), so its geometry is computed once.
struct PyTissue {
  tv::Tissue t;
  std::map<std::string, std::vector<double>> fields;
  std::string kind;    // "checkpoint" | "mesh" | "vtu" | "builder" | "polygons" | "simulation"
  std::string source;  // the path or the builder's name
  double time = std::numeric_limits<double>::quiet_NaN();  // model time (simulation snapshots)

  const tv::Geometry& geometry() const {
    if (!geo) {
      geo.emplace();
      tv::compute_geometry(t.topo, t.X, *geo);
    }
    return *geo;
  }
  tv::CellFields cell_fields() const {
    tv::CellFields f;
    for (const auto& [k, v] : fields) f.emplace_back(k, v);
    return f;
  }

 private:
  mutable std::optional<tv::Geometry> geo;
};

inline py::array_t<double> vec_array(const double* p, py::ssize_t n) {
  py::array_t<double> a(n);
  std::copy(p, p + n, a.mutable_data());
  return a;
}
inline py::array_t<double> vec_array(const std::vector<double>& v) {
  return vec_array(v.data(), static_cast<py::ssize_t>(v.size()));
}
inline py::array_t<std::int64_t> id_array(const std::vector<std::int64_t>& v) {
  py::array_t<std::int64_t> a(static_cast<py::ssize_t>(v.size()));
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
// A 3 x N column-major Eigen matrix as an (N, 3) C-ordered array (the same memory layout).
inline py::array_t<double> rows3(const Eigen::Matrix3Xd& M) {
  py::array_t<double> a({static_cast<py::ssize_t>(M.cols()), py::ssize_t{3}});
  std::copy(M.data(), M.data() + M.size(), a.mutable_data());
  return a;
}

inline std::shared_ptr<PyTissue> wrap(tv::Tissue t, std::string kind, std::string source) {
  auto p = std::make_shared<PyTissue>();
  p->t = std::move(t);
  p->kind = std::move(kind);
  p->source = std::move(source);
  return p;
}

#ifdef TV_HAVE_SIMULATION
void bind_simulation(py::module_& m);
#endif

}  // namespace tv::python
