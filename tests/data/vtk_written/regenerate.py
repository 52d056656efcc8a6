#!/usr/bin/python3
"""Writes the files of tests/data/vtk_written/ with VTK's own writers.

The input is the small mixed-cell grid that vtk_written_test writes in the project's own format
(build/test-output/vtk_written/source/: grid.vtu, and pieces/grid.pvtu over two pieces). Every
variant below is what VTK 9.1's writers (Debian 12's python3-vtk9) make of it, decorated with the
arrays such files carry besides the field: dataset-level FieldData of every array type (string QA
records as an Exodus conversion has them, bit, vtkIdType, every integer width, variants), string, bit
and id point and cell arrays, active scalars, vectors (with component names), normals, texture
coordinates and tensors, so that the readers meet every keyword and element VTK writes.

    ./build/bin/vtk_written_test          # writes the source grid (and fails until this has run)
    tests/data/vtk_written/regenerate.py  # [SOURCE_DIR [OUT_DIR]]

Runs with Debian's /usr/bin/python3 (python3-vtk9 installs there), and needs no numpy.
"""
import os
import shutil
import sys

import vtk

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.normpath(os.path.join(HERE, "..", "..", ".."))


def read_vtu(path):
    r = vtk.vtkXMLUnstructuredGridReader()
    r.SetFileName(path)
    r.Update()
    if r.GetOutput().GetNumberOfCells() == 0:
        sys.exit(f"{path}: no cells read")
    ug = vtk.vtkUnstructuredGrid()
    ug.DeepCopy(r.GetOutput())
    return ug


def strings(name, values):
    a = vtk.vtkStringArray()
    a.SetName(name)
    for v in values:
        a.InsertNextValue(v)
    return a


def numbers(cls, name, values, components=1):
    a = cls()
    a.SetName(name)
    a.SetNumberOfComponents(components)
    values = list(values)
    a.SetNumberOfTuples(len(values) // components)
    for i, v in enumerate(values):
        a.SetComponent(i // components, i % components, float(v))
    return a


def decorate(ug, legacy):
    """Adds the arrays a real file carries besides the field to render."""
    fd = ug.GetFieldData()
    fd.AddArray(strings("QA Records", ["CONVERT 1.0", "", "two\nlines", "x" * 70, "100% sure"]))
    fd.AddArray(strings("Information", ["converted by VTK", "caf\u00e9"]))
    fd.AddArray(numbers(vtk.vtkBitArray, "Mask", [i % 3 == 0 for i in range(11)]))
    fd.AddArray(numbers(vtk.vtkIdTypeArray, "Ids", [7, 8, 9]))
    for cls, name in [(vtk.vtkCharArray, "Char"), (vtk.vtkSignedCharArray, "SignedChar"),
                      (vtk.vtkUnsignedCharArray, "UnsignedChar"), (vtk.vtkShortArray, "Short"),
                      (vtk.vtkUnsignedShortArray, "UnsignedShort"), (vtk.vtkIntArray, "Int"),
                      (vtk.vtkUnsignedIntArray, "UnsignedInt"), (vtk.vtkLongArray, "Long"),
                      (vtk.vtkUnsignedLongArray, "UnsignedLong"), (vtk.vtkLongLongArray, "LongLong"),
                      (vtk.vtkUnsignedLongLongArray, "UnsignedLongLong"), (vtk.vtkFloatArray, "Float"),
                      (vtk.vtkDoubleArray, "TimeValue")]:
        # Every C type has a legacy name of its own; XML files spell them Int8 ... Float64.
        if legacy or name in ("SignedChar", "UnsignedLongLong", "TimeValue"):
            fd.AddArray(numbers(cls, name, [1, 2]))
    if legacy:
        # The XML writers do not write variant arrays; the legacy writer does, as text.
        var = vtk.vtkVariantArray()
        var.SetName("Variants")
        var.InsertNextValue(vtk.vtkVariant("hello there"))
        var.InsertNextValue(vtk.vtkVariant(42))
        fd.AddArray(var)

    n, c = ug.GetNumberOfPoints(), ug.GetNumberOfCells()
    pd, cd = ug.GetPointData(), ug.GetCellData()
    pd.AddArray(strings("node_name", ["" if i % 5 == 1 else f"node {i}" for i in range(n)]))
    pd.AddArray(numbers(vtk.vtkBitArray, "node_flag", [i % 2 for i in range(n)]))
    pd.SetGlobalIds(numbers(vtk.vtkIdTypeArray, "node_id", range(100, 100 + n)))
    if legacy:
        # String pedigree ids crash VTK 9.1's XML writers (a segmentation fault); legacy files have them.
        pd.SetPedigreeIds(strings("node_pedigree", [f"p {i}" for i in range(n)]))
    pd.SetActiveScalars("pressure")
    velocity = pd.GetArray("velocity")
    for k, name in enumerate("uvw"):
        velocity.SetComponentName(k, name)
    pd.SetActiveVectors("velocity")
    cd.AddArray(strings("cell_label", [f"cell {i}" for i in range(c)]))
    cd.AddArray(numbers(vtk.vtkBitArray, "cell_flag", [i % 3 == 0 for i in range(c)]))
    cd.AddArray(numbers(vtk.vtkIntArray, "material", [i % 4 for i in range(c)]))
    if legacy:
        # The attribute kinds that have keywords of their own in legacy files.
        pd.SetNormals(numbers(vtk.vtkFloatArray, "normal", [0.0, 0.0, 1.0] * n, 3))
        pd.SetTCoords(numbers(vtk.vtkFloatArray, "uv", [0.25, 0.75] * n, 2))
        pd.SetTensors(numbers(vtk.vtkFloatArray, "stress", [0.5] * (9 * n), 9))
        # Unsigned char active scalars are written as COLOR_SCALARS.
        cd.SetScalars(numbers(vtk.vtkUnsignedCharArray, "colour", [i % 256 for i in range(3 * c)], 3))
        cd.SetTensors(numbers(vtk.vtkFloatArray, "strain", [0.125] * (6 * c), 6))
    # Caches the points' L2_NORM_RANGE information key, which the XML writers then write as an
    # <InformationKey> inside the Points DataArray and the legacy writer as METADATA.
    ug.GetPoints().GetData().GetRange(-1)
    return ug


def write_xml(ug, path, mode, compressor=None, header64=False, int32_ids=False, big_endian=False,
              encode_appended=False):
    w = vtk.vtkXMLUnstructuredGridWriter()
    w.SetInputData(ug)
    w.SetFileName(path)
    {"ascii": w.SetDataModeToAscii, "binary": w.SetDataModeToBinary,
     "appended": w.SetDataModeToAppended}[mode]()
    w.SetEncodeAppendedData(encode_appended)
    if compressor is None:
        w.SetCompressorTypeToNone()
    else:
        {"zlib": w.SetCompressorTypeToZLib, "lz4": w.SetCompressorTypeToLZ4,
         "lzma": w.SetCompressorTypeToLZMA}[compressor]()
    if header64:
        w.SetHeaderTypeToUInt64()
    else:
        w.SetHeaderTypeToUInt32()
    if int32_ids:
        w.SetIdTypeToInt32()
    if big_endian:
        w.SetByteOrderToBigEndian()
    if not w.Write():
        sys.exit(f"{path}: the VTK writer failed")


def write_legacy(ug, path, version, binary):
    w = vtk.vtkUnstructuredGridWriter()
    w.SetInputData(ug)
    w.SetFileName(path)
    w.SetFileVersion(version)
    if binary:
        w.SetFileTypeToBinary()
    if not w.Write():
        sys.exit(f"{path}: the VTK writer failed")


def main():
    source = sys.argv[1] if len(sys.argv) > 1 else os.path.join(ROOT, "build/test-output/vtk_written/source")
    out = sys.argv[2] if len(sys.argv) > 2 else HERE
    grid = os.path.join(source, "grid.vtu")
    if not os.path.exists(grid):
        sys.exit(f"{grid} does not exist: run vtk_written_test first, it writes the source grid")
    for entry in os.listdir(out):
        p = os.path.join(out, entry)
        if entry.endswith((".vtu", ".vtk")):
            os.remove(p)
        elif entry in ("pvtu", "vtm"):
            shutil.rmtree(p)

    xml = decorate(read_vtu(grid), legacy=False)
    legacy = decorate(read_vtu(grid), legacy=True)
    o = lambda name: os.path.join(out, name)
    write_xml(xml, o("vtu_ascii.vtu"), "ascii")
    write_xml(xml, o("vtu_binary.vtu"), "binary")
    write_xml(xml, o("vtu_binary_zlib.vtu"), "binary", "zlib")
    write_xml(xml, o("vtu_binary_lz4_header64.vtu"), "binary", "lz4", header64=True)
    write_xml(xml, o("vtu_binary_lzma.vtu"), "binary", "lzma")
    write_xml(xml, o("vtu_appended_raw.vtu"), "appended", header64=True)
    write_xml(xml, o("vtu_appended_raw_zlib_int32.vtu"), "appended", "zlib", int32_ids=True)
    write_xml(xml, o("vtu_appended_raw_lz4.vtu"), "appended", "lz4")
    write_xml(xml, o("vtu_appended_raw_lzma_header64.vtu"), "appended", "lzma", header64=True)
    write_xml(xml, o("vtu_appended_base64.vtu"), "appended", encode_appended=True)
    write_xml(xml, o("vtu_appended_base64_zlib_bigendian.vtu"), "appended", "zlib", big_endian=True,
              encode_appended=True)
    write_legacy(legacy, o("legacy_42_ascii.vtk"), 42, False)
    write_legacy(legacy, o("legacy_42_binary.vtk"), 42, True)
    write_legacy(legacy, o("legacy_51_ascii.vtk"), 51, False)
    # (VTK 9.1's legacy writer writes OFFSETS and CONNECTIVITY as vtktypeint64 whatever the storage.)
    write_legacy(legacy, o("legacy_51_binary.vtk"), 51, True)

    # A .pvtu over the source's two pieces: the parallel writer asks the parallel reader upstream for
    # piece i of 2, which is the source's piece file i.
    reader = vtk.vtkXMLPUnstructuredGridReader()
    reader.SetFileName(os.path.join(source, "pieces", "grid.pvtu"))
    os.makedirs(o("pvtu"))
    w = vtk.vtkXMLPUnstructuredGridWriter()
    w.SetInputConnection(reader.GetOutputPort())
    w.SetFileName(o("pvtu/grid.pvtu"))
    w.SetNumberOfPieces(2)
    w.SetStartPiece(0)
    w.SetEndPiece(1)
    w.SetDataModeToBinary()
    if not w.Write():
        sys.exit("pvtu/grid.pvtu: the VTK writer failed")

    # A .vtm whose first block is a nested multiblock holding piece 0, then piece 1, then an empty
    # block: the readers flatten it to the two pieces in order.
    pieces = [read_vtu(os.path.join(source, "pieces", f"grid_{i}.vtu")) for i in range(2)]
    inner = vtk.vtkMultiBlockDataSet()
    inner.SetBlock(0, pieces[0])
    inner.GetMetaData(0).Set(vtk.vtkCompositeDataSet.NAME(), "first half")
    mb = vtk.vtkMultiBlockDataSet()
    mb.SetBlock(0, inner)
    mb.GetMetaData(0).Set(vtk.vtkCompositeDataSet.NAME(), "inner")
    mb.SetBlock(1, pieces[1])
    mb.GetMetaData(1).Set(vtk.vtkCompositeDataSet.NAME(), "second half")
    mb.SetBlock(2, None)
    os.makedirs(o("vtm"))
    w = vtk.vtkXMLMultiBlockDataWriter()
    w.SetInputData(mb)
    w.SetFileName(o("vtm/grid.vtm"))
    w.SetDataModeToAppended()
    w.SetCompressorTypeToLZ4()
    if not w.Write():
        sys.exit("vtm/grid.vtm: the VTK writer failed")

    total = 0
    for dirpath, _, files in os.walk(out):
        for f in sorted(files):
            if f.endswith((".vtu", ".vtk", ".pvtu", ".vtm")):
                size = os.path.getsize(os.path.join(dirpath, f))
                total += size
                print(f"{os.path.relpath(os.path.join(dirpath, f), out):45s} {size:7d} bytes")
    print(f"{'total':45s} {total:7d} bytes")


if __name__ == "__main__":
    main()
