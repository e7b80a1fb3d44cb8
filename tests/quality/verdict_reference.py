#!/usr/bin/env python3
"""Reference element quality from the real Verdict library inside VTK (vtkMeshQuality).

Usage: verdict_reference.py ELEMENTS_FILE

ELEMENTS_FILE holds one element per line: the word "hex" followed by 24 numbers (8 nodes,
VTK order) or "quad" followed by 12 numbers (4 nodes, VTK order). For each element, in input
order, one line is printed: the element type, then Verdict's jacobian, scaled_jacobian,
condition and oddy, each with 17 significant digits.

The C++ test test_quality runs this script and compares the numbers with vdbmesh's
Convention::Verdict. Exit status 2 with a one-line message when VTK cannot be imported or the
file is malformed.
"""
import sys


def fail(message):
    sys.stderr.write(message + "\n")
    sys.exit(2)


try:
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import VTK_HEXAHEDRON, VTK_QUAD, vtkUnstructuredGrid
    from vtkmodules.vtkFiltersVerdict import vtkMeshQuality
except ImportError as error:
    fail("verdict_reference.py: cannot import VTK (%s) (install python3-vtk9)" % error)


def read_elements(path):
    elements = []
    try:
        lines = open(path).read().splitlines()
    except OSError as error:
        fail("%s: cannot read (%s)" % (path, error.strerror))
    for number, line in enumerate(lines, 1):
        words = line.split()
        if not words:
            continue
        kind, values = words[0], words[1:]
        nodes = {"hex": 8, "quad": 4}.get(kind)
        if nodes is None or len(values) != 3 * nodes:
            fail("%s:%d: expected 'hex' + 24 numbers or 'quad' + 12 numbers" % (path, number))
        try:
            coords = [float(v) for v in values]
        except ValueError:
            fail("%s:%d: not a number" % (path, number))
        elements.append((kind, [coords[3 * i:3 * i + 3] for i in range(nodes)]))
    return elements


def build_grid(elements):
    points = vtkPoints()
    points.SetDataTypeToDouble()
    grid = vtkUnstructuredGrid()
    grid.Allocate(len(elements))
    for kind, nodes in elements:
        ids = [points.InsertNextPoint(*p) for p in nodes]
        grid.InsertNextCell(VTK_HEXAHEDRON if kind == "hex" else VTK_QUAD, len(ids), ids)
    grid.SetPoints(points)
    return grid


def measure(grid, hex_setter, quad_setter):
    quality = vtkMeshQuality()
    quality.SetInputData(grid)
    getattr(quality, hex_setter)()
    getattr(quality, quad_setter)()
    quality.Update()
    array = quality.GetOutput().GetCellData().GetArray("Quality")
    if array is None:
        fail("verdict_reference.py: vtkMeshQuality produced no 'Quality' cell array")
    return [array.GetValue(i) for i in range(array.GetNumberOfTuples())]


def main():
    if len(sys.argv) != 2:
        fail("usage: verdict_reference.py ELEMENTS_FILE")
    elements = read_elements(sys.argv[1])
    grid = build_grid(elements)
    columns = [
        measure(grid, "SetHexQualityMeasureToJacobian", "SetQuadQualityMeasureToJacobian"),
        measure(grid, "SetHexQualityMeasureToScaledJacobian", "SetQuadQualityMeasureToScaledJacobian"),
        measure(grid, "SetHexQualityMeasureToCondition", "SetQuadQualityMeasureToCondition"),
        measure(grid, "SetHexQualityMeasureToOddy", "SetQuadQualityMeasureToOddy"),
    ]
    for i, (kind, _) in enumerate(elements):
        print(kind, " ".join("%.17g" % column[i] for column in columns))


if __name__ == "__main__":
    main()
