"""Reads a .vtu, legacy .vtk, .ply or .obj file with VTK's own readers and prints what the writer tests check.

Usage: read_vtk.py FILE
Prints one fact per line:
  points N / cells M / type T COUNT (per distinct VTK cell type)
  array cell|point NAME COMPONENTS TUPLES V0 V1 ...   (names with spaces are printed with %20)
  size SUM MIN   (vtkCellSizeFilter: volume of 3D cells, else area)
  quality SUM MIN (vtkMeshQuality: hex volume, else quad area; only for hex/quad cells)
Exits 1 with a message when VTK cannot read the file.
"""
import sys

# Only the modules needed: importing all of `vtk` takes seconds.
from vtkmodules.vtkCommonCore import vtkOutputWindow, vtkStringOutputWindow
from vtkmodules.vtkFiltersVerdict import vtkCellSizeFilter, vtkMeshQuality
from vtkmodules.vtkIOGeometry import vtkOBJReader
from vtkmodules.vtkIOLegacy import vtkUnstructuredGridReader
from vtkmodules.vtkIOPLY import vtkPLYReader
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader


def main(path):
    if path.endswith(".vtu"):
        reader = vtkXMLUnstructuredGridReader()
    elif path.endswith(".ply"):
        reader = vtkPLYReader()
    elif path.endswith(".obj"):
        reader = vtkOBJReader()
    else:
        reader = vtkUnstructuredGridReader()
        reader.ReadAllScalarsOn()
        reader.ReadAllFieldsOn()
        reader.ReadAllVectorsOn()
    reader.SetFileName(path)
    errors = vtkStringOutputWindow()
    vtkOutputWindow.SetInstance(errors)
    reader.Update()
    grid = reader.GetOutput()
    if errors.GetOutput().strip() and "ERROR" in errors.GetOutput():
        print("vtk error: " + errors.GetOutput().replace("\n", " "))
        return 1
    print("points %d" % grid.GetNumberOfPoints())
    print("cells %d" % grid.GetNumberOfCells())
    types = {}
    for i in range(grid.GetNumberOfCells()):
        t = grid.GetCellType(i)
        types[t] = types.get(t, 0) + 1
    for t in sorted(types):
        print("type %d %d" % (t, types[t]))
    for kind, data in (("cell", grid.GetCellData()), ("point", grid.GetPointData())):
        for k in range(data.GetNumberOfArrays()):
            a = data.GetAbstractArray(k)
            values = [a.GetVariantValue(i).ToDouble() for i in range(a.GetNumberOfValues())]
            print("array %s %s %d %d %s" % (kind, a.GetName().replace(" ", "%20"),
                                             a.GetNumberOfComponents(), a.GetNumberOfTuples(),
                                             " ".join(repr(v) for v in values)))

    sizes = vtkCellSizeFilter()
    sizes.SetInputData(grid)
    sizes.Update()
    three_d = 12 in types
    s = sizes.GetOutput().GetCellData().GetArray("Volume" if three_d else "Area")
    vals = [s.GetValue(i) for i in range(s.GetNumberOfTuples())]
    print("size %r %r" % (sum(vals), min(vals)))

    if 12 not in types and 9 not in types:
        return 0
    quality = vtkMeshQuality()
    quality.SetInputData(grid)
    if three_d:
        quality.SetHexQualityMeasureToVolume()
    else:
        quality.SetQuadQualityMeasureToArea()
    quality.Update()
    q = quality.GetOutput().GetCellData().GetArray("Quality")
    vals = [q.GetValue(i) for i in range(q.GetNumberOfTuples())]
    print("quality %r %r" % (sum(vals), min(vals)))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
