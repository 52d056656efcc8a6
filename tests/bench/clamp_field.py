#!/usr/bin/python3
"""Writes a copy of a grid with one point field clamped at a percentile of its values, as one .vtu.

A saturated field (a volume fraction of 1 in a liquid, a limiter's ceiling) puts many nodes exactly at
the field's maximum, so a transfer function rising to full opacity there is opaque on whole faces,
edges and corners of the cells around it: the case the counts' closed form at an opaque end and the
octants' line rule exist for (docs/BENCHMARKS.md). Needs Debian's python3-vtk9.

usage: clamp_field.py IN.(p)vtu OUT.vtu FIELD PERCENTILE
"""
import sys

import vtk


def main():
    if len(sys.argv) != 5:
        sys.exit(__doc__)
    src, dst, field, percentile = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
    reader = vtk.vtkXMLPUnstructuredGridReader() if src.endswith(".pvtu") else vtk.vtkXMLUnstructuredGridReader()
    reader.SetFileName(src)
    reader.Update()
    merge = vtk.vtkAppendFilter()  # the pieces as one grid, their shared points merged
    merge.AddInputData(reader.GetOutput())
    merge.MergePointsOn()
    merge.Update()
    grid = merge.GetOutput()
    values = grid.GetPointData().GetArray(field)
    if values is None:
        sys.exit(f"{src}: no point field '{field}'")
    v = [values.GetValue(i) for i in range(values.GetNumberOfTuples())]
    ceiling = sorted(v)[min(len(v) - 1, int(len(v) * percentile / 100))]
    clamped = vtk.vtkFloatArray()
    clamped.SetName(field)
    clamped.SetNumberOfTuples(len(v))
    for i, x in enumerate(v):
        clamped.SetValue(i, min(x, ceiling))
    out = vtk.vtkUnstructuredGrid()
    out.SetPoints(grid.GetPoints())
    out.SetCells(grid.GetCellTypesArray(), grid.GetCells())
    out.GetPointData().AddArray(clamped)
    writer = vtk.vtkXMLUnstructuredGridWriter()
    writer.SetFileName(dst)
    writer.SetInputData(out)
    writer.SetCompressorTypeToZLib()
    if not writer.Write():
        sys.exit(f"{dst}: could not write")
    at_max = sum(1 for x in v if x >= ceiling) / len(v)
    print(f"{dst}: {grid.GetNumberOfCells()} cells, {field} clamped at {ceiling:g}, {100 * at_max:.1f} % of nodes there")


if __name__ == "__main__":
    main()
