#!/usr/bin/python3
"""Writes the VTK fixture files of tests/data/vtk/ with the tools users have (not run by CI).

usage: /usr/bin/python3 tests/data/vtk/make_fixtures.py BUILD/turingvertex [--check-only]

Needs Debian's `paraview` (pvbatch 5.11) and python3-meshio (5.0). Steps:
 1. `turingvertex generate aggregate --cells 6 --seed 3 -o source.vtu`: the reference tissue (ours,
    binary appended zlib); a zero-length run on it writes ours with every run array
    (run_binary.vtu, run_ascii.vtu: parent, birth_t, neighbours).
 2. pvbatch (ParaView 5.11, Debian paraview + python3-paraview) reads source.vtu and saves it the
    ways ParaView does: its default (appended raw, uncompressed, UInt64 headers), zlib-compressed
    appended raw and base64, inline base64 binary with UInt32 headers (zlib and not), ASCII (with
    <InformationKey> blocks), legacy .vtk ASCII and binary.
 3. meshio 5.0 reads source.vtu and writes VTU binary (zlib) and ASCII, and legacy .vtk.
 4. Ours read back by the other tools: pvbatch and meshio read source.vtu and run_*.vtu and must
    find the same cells, faces and points; pvbatch's Cell Size volume is compared with our
    `volume` array (on the fixture and on a 100-cell vesicle: the volume convention, docs/outputs.md).
The GoogleTest side (tests/test_vtk_formats.cpp) reads every fixture with our reader.
"""
import json
import os
import subprocess
import sys
import tempfile

HERE = os.path.dirname(os.path.abspath(__file__))

PV_SCRIPT = r'''
import json, sys
from paraview.simple import *
from paraview import servermanager as sm
from vtkmodules.numpy_interface import dataset_adapter as dsa
import paraview
src, outdir, mode = sys.argv[1], sys.argv[2], sys.argv[3]
def summary(path):
    r = OpenDataFile(path)
    size = CellSize(Input=r)
    size.ComputeVolume = 1
    size.UpdatePipeline()
    d = sm.Fetch(size)
    w = dsa.WrapDataObject(d)
    nfaces = [d.GetCell(j).GetNumberOfFaces() for j in range(d.GetNumberOfCells())]
    arrays = [d.GetCellData().GetArrayName(k) for k in range(d.GetCellData().GetNumberOfArrays())]
    vol_ours = [float(x) for x in w.CellData['volume']] if 'volume' in arrays else []
    return {"cells": d.GetNumberOfCells(), "points": d.GetNumberOfPoints(), "faces": nfaces,
            "types": sorted(set(d.GetCellType(j) for j in range(d.GetNumberOfCells()))),
            "vtk_volume": [float(x) for x in w.CellData['Volume']], "volume": vol_ours, "arrays": arrays}
if mode == "write":
    r = XMLUnstructuredGridReader(FileName=[src])
    o = lambda n: outdir + "/" + n
    SaveData(o("paraview_default.vtu"), proxy=r)  # appended raw, uncompressed, UInt64 headers
    SaveData(o("paraview_zlib.vtu"), proxy=r, CompressorType="ZLib")
    SaveData(o("paraview_zlib_base64.vtu"), proxy=r, CompressorType="ZLib", EncodeAppendedData=1)
    # ParaView 5.11's writer proxy has no HeaderType: its own VTK (vtkmodules) writes UInt32 headers
    from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridWriter
    grid = sm.Fetch(r)
    for name, zlib in (("paraview_binary_zlib_uint32.vtu", True), ("paraview_binary_uint32.vtu", False)):
        w = vtkXMLUnstructuredGridWriter()
        w.SetInputData(grid)
        w.SetFileName(o(name))
        w.SetDataModeToBinary()
        w.SetHeaderTypeToUInt32()
        if zlib:
            w.SetCompressorTypeToZLib()
        else:
            w.SetCompressorTypeToNone()
        assert w.Write() == 1
    SaveData(o("paraview_ascii.vtu"), proxy=r, DataMode="Ascii")
    SaveData(o("paraview_legacy_ascii.vtk"), proxy=r, FileType="Ascii")
    SaveData(o("paraview_legacy_binary.vtk"), proxy=r, FileType="Binary")
    print(json.dumps({"version": paraview.__version__ if hasattr(paraview, "__version__") else GetParaViewVersion().__str__()}))
else:
    print(json.dumps({p: summary(p) for p in sys.argv[4:]}))
'''


def run(cmd, **kw):
    print("+", " ".join(cmd), file=sys.stderr)
    r = subprocess.run(cmd, text=True, capture_output=True, **kw)
    if r.returncode != 0:
        sys.exit(f"{cmd[0]} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return r.stdout


def pv(*args):
    with tempfile.NamedTemporaryFile("w", suffix=".py", delete=False) as f:
        f.write(PV_SCRIPT)
    try:
        out = run(["pvbatch", "--force-offscreen-rendering", f.name, *args])
    finally:
        os.unlink(f.name)
    return json.loads(out.strip().splitlines()[-1])


def meshio_summary(path):
    import meshio
    import numpy as np
    m = meshio.read(path)
    cells = sum(len(b.data) for b in m.cells)
    faces = [len(c) for b in m.cells for c in b.data]
    return {"cells": cells, "points": len(m.points), "faces": faces, "blocks": [b.type for b in m.cells],
            "arrays": sorted(m.cell_data), "field_data": sorted(m.field_data),
            "neighbours_shape": list(np.concatenate(m.cell_data["neighbours"]).shape) if "neighbours" in m.cell_data else None}


def main():
    tv = os.path.abspath(sys.argv[1])
    check_only = "--check-only" in sys.argv
    os.chdir(HERE)
    import meshio
    versions = {"meshio": meshio.__version__}
    if not check_only:
        run([tv, "generate", "aggregate", "--cells", "6", "--seed", "3", "-o", "source.vtu"])
        with tempfile.TemporaryDirectory() as d:
            for fmt in ("binary", "ascii"):
                run([tv, "run", "default", "--quiet", "--out", f"{d}/{fmt}", "--set", "tissue.kind=mesh", "--set",
                     "tissue.path=source.vtu", "--set", "run.t_end=0", "--set", f"output.vtu_format={fmt}",
                     "--set", "output.checkpoint=false"])
                os.replace(f"{d}/{fmt}/tissue_0000.vtu", f"run_{fmt}.vtu")
        versions["paraview"] = pv("source.vtu", HERE, "write")["version"]
        m = meshio.read("source.vtu")
        meshio.write("meshio_binary.vtu", m, binary=True)  # meshio's default: zlib, UInt64? (see the file)
        meshio.write("meshio_ascii.vtu", m, binary=False)
        for name, binary in (("meshio_legacy_ascii.vtk", False), ("meshio_legacy_binary.vtk", True)):
            try:
                meshio.write(name, m, binary=binary)
            except Exception as e:  # noqa: BLE001 - report what meshio cannot write
                print(f"meshio cannot write {name}: {type(e).__name__}: {e}", file=sys.stderr)
                if os.path.exists(name):
                    os.unlink(name)
    # 4. ours read by the other tools
    ours = ["source.vtu", "run_binary.vtu", "run_ascii.vtu"]
    pvs = pv("-", HERE, "read", *[os.path.join(HERE, p) for p in ours])
    report = {"versions": versions, "paraview_reads_ours": {}, "meshio_reads_ours": {}}
    for p in ours:
        s = pvs[os.path.join(HERE, p)]
        rel = [abs(a - b) / b for a, b in zip(s["vtk_volume"], s["volume"])]
        report["paraview_reads_ours"][p] = {"cells": s["cells"], "types": s["types"], "faces": s["faces"],
                                            "arrays": s["arrays"],
                                            "max_rel_volume_difference": max(rel) if rel else None}
        report["meshio_reads_ours"][p] = m = meshio_summary(p)
        # both tools find our 6 polyhedra, the same faces per cell, and the run's arrays
        assert s["cells"] == m["cells"] == 6 and s["types"] == [42], (p, s, m)
        assert s["faces"] == m["faces"], (p, s["faces"], m["faces"])
        if p.startswith("run_"):
            for a in ("parent", "birth_t", "neighbour_count", "neighbours", "volume"):
                assert a in s["arrays"] and a in m["arrays"], (p, a)
        assert m["field_data"] == ["volume_convention"], m
    with tempfile.TemporaryDirectory() as d:
        run([tv, "generate", "vesicle", "--cells", "100", "--seed", "1", "-o", f"{d}/vesicle.vtu"])
        s = pv("-", d, "read", f"{d}/vesicle.vtu")[f"{d}/vesicle.vtu"]
        # mixed polyhedra (cells of several vertex counts): what meshio 5 could not read before
        m = meshio_summary(f"{d}/vesicle.vtu")
        assert s["cells"] == m["cells"] == 100 and len(m["blocks"]) > 1 and s["faces"] == m["faces"], m
        report["meshio_reads_vesicle100_blocks"] = m["blocks"]
        rel = [(a - b) / b for a, b in zip(s["vtk_volume"], s["volume"])]
        report["vesicle100_vtk_minus_ours_relative"] = {"min": min(rel), "max": max(rel),
                                                         "mean": sum(rel) / len(rel)}
    print(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
