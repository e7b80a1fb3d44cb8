/// @file dealii_client.cpp
/// @brief A deal.II client of vdbmesh's files: reads each given .msh (GridIn::read_msh), .inp
/// (GridIn::read_abaqus) or ASCII legacy .vtk (GridIn::read_vtk; it has no boundary ids) hex mesh, checks its boundary ids and cell measures, and solves a
/// patch test on it: Laplace's equation with a linear field prescribed on every boundary, which
/// trilinear (Q1) elements reproduce exactly on any valid hex mesh. All files given must read as
/// the same mesh. Usage: dealii_client IDS FILE... (IDS: the expected boundary ids, "1" or
/// "1,2"). Prints one line per file; exits 1 on the first failed check.
#include <deal.II/base/function.h>
#include <deal.II/base/quadrature_lib.h>
#include <deal.II/dofs/dof_handler.h>
#include <deal.II/dofs/dof_tools.h>
#include <deal.II/fe/fe_q.h>
#include <deal.II/grid/grid_in.h>
#include <deal.II/grid/tria.h>
#include <deal.II/lac/dynamic_sparsity_pattern.h>
#include <deal.II/lac/precondition.h>
#include <deal.II/lac/solver_cg.h>
#include <deal.II/lac/sparse_matrix.h>
#include <deal.II/lac/vector.h>
#include <deal.II/numerics/matrix_tools.h>
#include <deal.II/numerics/vector_tools.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>

namespace {

using namespace dealii;

/// The prescribed field: linear, so the exact solution is in the Q1 space.
struct LinearField : Function<3> {
    double value(const Point<3>& p, unsigned int) const override { return 1.0 + p[0] + 2.0 * p[1] - 3.0 * p[2]; }
};

struct Summary {
    unsigned cells = 0, vertices = 0;
    double volume = 0;
    std::map<types::boundary_id, unsigned> facesById;
};

bool endsWith(const std::string& s, const std::string& tail)
{
    return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

void read(const std::string& path, Triangulation<3>& tria)
{
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open the file");
    GridIn<3> grid;
    grid.attach_triangulation(tria);
    if (endsWith(path, ".msh")) grid.read_msh(in);
    else if (endsWith(path, ".inp")) grid.read_abaqus(in);
    else if (endsWith(path, ".vtk")) grid.read_vtk(in);
    else throw std::runtime_error("not a .msh, .inp or .vtk file");
}

Summary summarize(const Triangulation<3>& tria)
{
    Summary s;
    s.cells = tria.n_active_cells();
    s.vertices = tria.n_used_vertices();
    for (const auto& cell : tria.active_cell_iterators()) {
        const double measure = cell->measure();
        if (!(measure > 0)) throw std::runtime_error("cell " + std::to_string(cell->active_cell_index()) +
                                                     " has measure " + std::to_string(measure));
        s.volume += measure;
        for (unsigned f = 0; f < GeometryInfo<3>::faces_per_cell; ++f)
            if (cell->face(f)->at_boundary()) ++s.facesById[cell->face(f)->boundary_id()];
    }
    return s;
}

/// Solves the patch test; returns the largest nodal error relative to the field's range.
double patchTestError(const Triangulation<3>& tria, const Summary& s, unsigned& steps)
{
    const FE_Q<3> fe(1);
    DoFHandler<3> dofs(tria);
    dofs.distribute_dofs(fe);
    DynamicSparsityPattern pattern(dofs.n_dofs());
    DoFTools::make_sparsity_pattern(dofs, pattern);
    SparsityPattern sparsity;
    sparsity.copy_from(pattern);
    SparseMatrix<double> matrix(sparsity);
    MatrixCreator::create_laplace_matrix(dofs, QGauss<3>(2), matrix);
    Vector<double> solution(dofs.n_dofs()), rhs(dofs.n_dofs());
    std::map<types::global_dof_index, double> prescribed;
    for (const auto& [id, count] : s.facesById) VectorTools::interpolate_boundary_values(dofs, id, LinearField(), prescribed);
    MatrixTools::apply_boundary_values(prescribed, matrix, solution, rhs);
    SolverControl control(20000, 1e-13 * rhs.l2_norm());
    SolverCG<Vector<double>> cg(control);
    PreconditionSSOR<SparseMatrix<double>> ssor;
    ssor.initialize(matrix, 1.2);
    cg.solve(matrix, solution, rhs, ssor);
    steps = control.last_step();
    Vector<double> exact(dofs.n_dofs());
    VectorTools::interpolate(dofs, LinearField(), exact);
    const double range = exact.linfty_norm();
    exact -= solution;
    return exact.linfty_norm() / range;
}

std::string describe(const Summary& s)
{
    std::ostringstream os;
    os << s.cells << " hexes, " << s.vertices << " vertices, volume " << s.volume << ", boundary faces by id:";
    for (const auto& [id, count] : s.facesById) os << ' ' << id << ':' << count;
    return os.str();
}

} // namespace

int main(int argc, char** argv)
{
    if (argc < 3) {
        std::cerr << "usage: dealii_client IDS FILE...\n";
        return 2;
    }
    std::map<types::boundary_id, bool> expected;
    {
        std::istringstream ids(argv[1]);
        for (std::string id; std::getline(ids, id, ',');) expected[types::boundary_id(std::stoul(id))] = true;
    }
    Summary first;
    for (int i = 2; i < argc; ++i) {
        const std::string path = argv[i];
        try {
            Triangulation<3> tria;
            read(path, tria);
            const Summary s = summarize(tria);
            for (const auto& [id, count] : s.facesById)
                if (!expected.count(id)) throw std::runtime_error("unexpected boundary id " + std::to_string(id) + " (" + describe(s) + ")");
            if (s.facesById.size() != expected.size()) throw std::runtime_error("missing boundary ids (" + describe(s) + ")");
            if (i == 2) first = s;
            else if (s.cells != first.cells || s.vertices != first.vertices || s.facesById != first.facesById ||
                     std::abs(s.volume - first.volume) > 1e-9 * first.volume)
                throw std::runtime_error("reads differently from " + std::string(argv[2]) + ": " + describe(s) +
                                         " against " + describe(first));
            unsigned steps = 0;
            const double error = patchTestError(tria, s, steps);
            std::cout << "deal.II reads " << path << ": " << describe(s) << "; patch test: CG " << steps
                      << " steps, largest nodal error " << error << " of the field\n";
            if (!(error < 1e-8)) throw std::runtime_error("the patch test's error is too large");
        } catch (const std::exception& e) {
            std::cerr << "dealii_client: " << path << ": " << e.what() << '\n';
            return 1;
        }
    }
    return 0;
}
