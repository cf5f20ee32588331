// turingvertex._core._Simulation: the library's steppable run (src/run/simulation.h) for Python.
// turingvertex.Simulation (_simulation.py) wraps it with scene handling and docstrings.
#include "src/run/simulation.h"

#include "python/bindings.h"

namespace py = pybind11;

namespace tv::python {

namespace {

struct PySimulation {
  std::unique_ptr<tv::Simulation> sim;
  std::string source;

  tv::Simulation& get() {
    if (!sim) throw tv::InvalidInput("Simulation: already closed");
    return *sim;
  }
};

py::dict result_dict(const tv::RunResult& r) {
  py::dict d;
  d["exit_code"] = r.exit_code;
  d["dir"] = r.dir;
  d["error"] = r.error;
  return d;
}

// _Simulation(text, source, out, overrides, quiet, overwrite): a scene's text parsed and its run
// set up as `turingvertex run` does.
std::unique_ptr<PySimulation> make_simulation(const std::string& text, const std::string& source,
                                              const std::optional<std::string>& out,
                                              const std::vector<std::string>& overrides, bool quiet,
                                              bool overwrite) {
  auto p = std::make_unique<PySimulation>();
  p->source = source;
  tv::scene::Scene sc = tv::scene::Scene::parse(text, source, overrides);
  tv::RunOptions opt;
  opt.out_dir = out.value_or("");
  opt.write_files = out.has_value();
  opt.quiet = quiet;
  opt.overwrite = overwrite;
  opt.scene_text = sc.resolved_toml();  // as `turingvertex run` does
  opt.catch_signals = false;            // Python keeps its own SIGINT handling
  py::gil_scoped_release nogil;
  p->sim = std::make_unique<tv::Simulation>(std::move(sc), std::move(opt));
  return p;
}

py::dict finish_simulation(PySimulation& p) {
  tv::Simulation& s = p.get();
  tv::RunResult r;
  {
    py::gil_scoped_release nogil;
    r = s.finish();
  }
  return result_dict(r);
}

}  // namespace

void bind_simulation(py::module_& m) {
  py::class_<PySimulation>(m, "_Simulation", "The library's tv::Simulation; use turingvertex.Simulation.")
      .def(py::init(&make_simulation), py::arg("text"), py::arg("source"), py::arg("out"),
           py::arg("overrides"), py::arg("quiet"), py::arg("overwrite"))
      .def("step",
           [](PySimulation& p) {
             tv::Simulation& s = p.get();
             py::gil_scoped_release nogil;
             return s.step();
           })
      .def("advance_to",
           [](PySimulation& p, double t) {
             tv::Simulation& s = p.get();
             py::gil_scoped_release nogil;
             return s.advance_to(t);
           })
      .def_property_readonly("time", [](PySimulation& p) { return p.get().time(); })
      .def_property_readonly("t_end", [](PySimulation& p) { return p.get().t_end(); })
      .def_property_readonly("status", [](PySimulation& p) { return p.get().status(); })
      .def_property_readonly("error", [](PySimulation& p) { return p.get().error(); })
      .def_property_readonly("dir", [](PySimulation& p) { return p.get().dir(); })
      .def_property_readonly("resolved_scene",
                             [](PySimulation& p) { return p.get().scene().resolved_toml(); })
      .def("tissue",
           [](PySimulation& p) {
             tv::Simulation& s = p.get();
             auto t = wrap(s.tissue(), "simulation", p.source);
             t->time = s.time();
             return t;
           })
      .def(
          "concentration",
          [](PySimulation& p, const std::string& species) {
            return vec_array(p.get().concentration(species));
          },
          py::arg("species"))
      .def(
          "set_concentration",
          [](PySimulation& p, const std::string& species,
             const py::array_t<double, py::array::c_style | py::array::forcecast>& c) {
            if (c.ndim() != 1)
              throw tv::InvalidInput("set_concentration('" + species +
                                     "'): expected one value per cell (a 1-D array)");
            p.get().set_concentration(species, std::vector<double>(c.data(), c.data() + c.shape(0)));
          },
          py::arg("species"), py::arg("values"))
      .def(
          "checkpoint",
          [](PySimulation& p, const std::string& path) {
            tv::Simulation& s = p.get();
            py::gil_scoped_release nogil;
            s.checkpoint(path);
          },
          py::arg("path"))
      .def("finish", &finish_simulation)
      .def("close", [](PySimulation& p) { p.sim.reset(); });
}

}  // namespace tv::python
