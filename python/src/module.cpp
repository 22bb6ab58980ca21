// The gmopt Python module (gmopt._gmopt): the library's models and solvers from numpy.
#include "py_model.hpp"

PYBIND11_MODULE(_gmopt, m) {
  m.doc() = "gmopt: energy minimisation on discrete pairwise graphical models (models from numpy, TRW-S, QPBO, "
            "alpha-expansion, swap, fusion moves, ICM, exhaustive search, the subproblem theorem).";
  m.attr("__version__") = std::to_string(GMOPT_VERSION_MAJOR) + "." + std::to_string(GMOPT_VERSION_MINOR) + "." +
                          std::to_string(GMOPT_VERSION_PATCH);
  gmopt::python::register_exceptions(m);
  gmopt::python::bind_models(m);
  gmopt::python::bind_solvers(m);
  gmopt::python::bind_subproblem(m);
}
