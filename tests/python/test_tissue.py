"""tv.load_tissue / Tissue: points, cells, and the geometry (volumes, areas, centroids) against
analytic values and an independent numpy implementation of the model's conventions."""

import json

import numpy as np
import pytest

import turingvertex as tv
from conftest import cli, source


def okuda_geometry(points, cells):
    """Independent reference (docs/model.md section 2): a face is the fan of triangles
    (c, a, b) around its length-weighted centre c = sum l_ab (a+b)/2 / sum l_ab; the cell volume
    is the sum of signed tetrahedra (origin, c, a, b), the area the sum of fan triangle areas, the
    centroid the volume-weighted mean of the tetrahedra's centroids."""
    vols, areas, cents = [], [], []
    for faces in cells:
        v = a = 0.0
        m = np.zeros(3)
        for loop in faces:
            P = points[loop]
            Q = np.roll(P, -1, axis=0)
            lens = np.linalg.norm(Q - P, axis=1)
            c = ((lens[:, None] * (P + Q) / 2).sum(axis=0)) / lens.sum()
            for p, q in zip(P, Q):
                tv6 = np.dot(c, np.cross(p, q))  # 6 x signed volume of (0, c, p, q)
                v += tv6 / 6
                m += tv6 / 6 * (c + p + q) / 4  # the origin is the fourth vertex
                a += np.linalg.norm(np.cross(p - c, q - c)) / 2
        vols.append(v)
        areas.append(a)
        cents.append(m / v)
    return np.array(vols), np.array(areas), np.array(cents)


def test_block_is_unit_cubes():
    t = tv.block(3, 2, 1)
    assert t.num_cells == 6 and len(t) == 6
    assert t.num_vertices == 4 * 3 * 2
    assert t.points.shape == (24, 3) and t.points.dtype == np.float64
    np.testing.assert_allclose(t.volumes(), 1.0, rtol=0, atol=1e-14)
    np.testing.assert_allclose(t.areas(), 6.0, rtol=0, atol=1e-13)
    # cell centres of unit cubes at integer corners: (i + 1/2, j + 1/2, 1/2)
    want = sorted((i + 0.5, j + 0.5, 0.5) for i in range(3) for j in range(2))
    got = sorted(map(tuple, np.round(t.centroids(), 12)))
    assert got == want
    # 6 cubes in a 3 x 2 layer share 3*1 + 2*2 = 7 faces
    assert len(t.adjacency()[0]) == 7
    np.testing.assert_allclose(t.adjacency()[2], 1.0, atol=1e-14)
    # every cube has 6 faces of 4 vertices; one bottom (basal) and one top (apical) face
    assert all(len(c) == 6 and all(len(f) == 4 for f in c) for c in t.cells)
    kinds = t.face_kinds
    assert kinds.count("apical") == 6 and kinds.count("basal") == 6
    assert t.check() == (True, [])


def test_cube_scales_analytically():
    a = 2.5
    t = tv.cube(a)
    assert t.volumes()[0] == pytest.approx(a**3, rel=1e-14)
    assert t.areas()[0] == pytest.approx(6 * a**2, rel=1e-14)
    np.testing.assert_allclose(t.centroids()[0], [a / 2] * 3, rtol=1e-14)


def test_tetrahedron_from_polygons():
    # analytic: volume |det(b-a, c-a, d-a)| / 6, centroid = vertex mean, area = sum of the triangles
    P = np.array([[0.0, 0, 0], [2, 0, 0], [0, 3, 0], [0, 0, 4]])
    faces = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]  # outward
    t = tv.from_polygons(P, [faces])
    assert t.volumes()[0] == pytest.approx(2 * 3 * 4 / 6, rel=1e-14)
    np.testing.assert_allclose(t.centroids()[0], P.mean(axis=0), rtol=1e-14)
    tri = lambda i, j, k: np.linalg.norm(np.cross(P[j] - P[i], P[k] - P[i])) / 2  # noqa: E731
    assert t.areas()[0] == pytest.approx(sum(tri(*f) for f in faces), rel=1e-14)
    np.testing.assert_array_equal(t.points, P)
    # the faces come back outward and as given (up to the starting vertex)
    assert sorted(tuple(sorted(f)) for f in t.cells[0]) == sorted(tuple(sorted(f)) for f in faces)


def test_from_polygons_refuses_bad_input():
    with pytest.raises(tv.InvalidInput, match="at least 4"):
        tv.from_polygons(np.eye(3), [[[0, 1, 2]]])
    with pytest.raises(ValueError, match=r"\(N, 3\)"):
        tv.from_polygons(np.zeros((4, 2)), [[[0, 1, 2]]])
    with pytest.raises(tv.InvalidInput, match="refers to vertex 9"):
        tv.from_polygons(np.zeros((4, 3)), [[[0, 1, 9], [0, 1, 2], [0, 2, 3], [1, 2, 3]]])


def test_vesicle_geometry_matches_the_model_conventions():
    # non-planar faces: only the fan around the length-weighted centre gives these numbers
    t = tv.load_tissue(source("meshes", "vesicle_200.obj"))
    v, a, c = okuda_geometry(t.points, t.cells)
    np.testing.assert_allclose(t.volumes(), v, rtol=1e-12)
    np.testing.assert_allclose(t.areas(), a, rtol=1e-12)
    np.testing.assert_allclose(t.centroids(), c, rtol=0, atol=1e-11)


def test_load_tissue_agrees_with_check():
    path = source("meshes", "vesicle_200.obj")
    t = tv.load_tissue(path)
    r = json.loads(cli("check", path, "--json").stdout)
    assert (t.num_cells, t.num_vertices, t.num_faces) == (r["cells"], r["vertices"], r["faces"])
    assert t.volumes().min() == r["volume_min"]
    assert t.volumes().max() == r["volume_max"]
    assert t.kind == "mesh" and t.source == path and t.species == []
    assert "id" in t.fields


def test_faces_and_face_cells_are_consistent():
    t = tv.generate("aggregate", 30, seed=2)
    faces, fc = t.faces, t.face_cells
    assert fc.shape == (t.num_faces, 2)
    per_cell = [set() for _ in range(t.num_cells)]
    for f, (c0, c1) in enumerate(fc):
        per_cell[c0].add(frozenset(faces[f]))
        if c1 >= 0:
            per_cell[c1].add(frozenset(faces[f]))
    assert [set(map(frozenset, c)) for c in t.cells] == per_cell
    np.testing.assert_allclose(
        t.areas(), [sum(t.face_areas()[f] for f in range(t.num_faces) if j in fc[f]) for j in range(t.num_cells)],
        rtol=1e-13,
    )


def test_generate_matches_the_cli(tmp_path):
    out = tmp_path / "v.obj"
    cli("generate", "vesicle", "--cells", 60, "--seed", 3, "-o", out)
    a = tv.load_tissue(str(out))
    b = tv.generate("vesicle", 60, seed=3)
    np.testing.assert_array_equal(a.points, b.points)  # 17 digits in the OBJ: the same doubles
    assert a.cells == b.cells
    np.testing.assert_array_equal(a.volumes(), b.volumes())


@pytest.mark.parametrize("ext", ["obj", "vtu"])
def test_save_round_trip(tmp_path, ext):
    t = tv.generate("sheet", 25, seed=4)
    p = str(tmp_path / f"t.{ext}")
    t.save(p)
    u = tv.load_tissue(p)
    assert u.kind == ("vtu" if ext == "vtu" else "mesh")
    np.testing.assert_array_equal(u.points, t.points)
    # the VTU writer may order the cells its own way: compare the sorted volumes
    np.testing.assert_allclose(np.sort(u.volumes()), np.sort(t.volumes()), rtol=1e-13)
    if ext == "vtu":
        assert sorted(u.fields["volume"]) == sorted(t.volumes())


def test_scale():
    t = tv.load_tissue(source("meshes", "sheet_200.obj"), scale=2.0)
    u = tv.load_tissue(source("meshes", "sheet_200.obj"))
    np.testing.assert_allclose(t.volumes(), 8 * u.volumes(), rtol=1e-13)
    with pytest.raises(tv.InvalidInput, match="scale"):
        tv.load_tissue(source("meshes", "sheet_200.obj"), scale=-1.0)


def test_load_errors_name_the_file(tmp_path):
    missing = str(tmp_path / "nope.obj")
    with pytest.raises(tv.ReadError, match="nope.obj") as e:
        tv.load_tissue(missing)
    assert isinstance(e.value, OSError)
    bad = tmp_path / "bad.vtu"
    bad.write_text("<VTKFile type='PolyData'></VTKFile>")
    with pytest.raises((tv.ReadError, tv.InvalidInput), match="bad.vtu"):
        tv.load_tissue(str(bad))
    with pytest.raises(tv.InvalidInput, match="species 'A'"):
        tv.block(1, 1, 1).concentration("A")
    with pytest.raises(tv.InvalidInput, match=r"\.obj.*\.vtu"):
        tv.block(1, 1, 1).save(str(tmp_path / "x.stl"))


def test_frames_and_docstrings():
    t = tv.block(2, 1, 1)
    df = t.cells_frame()
    assert list(df.columns[:9]) == ["id", "parent", "birth_t", "cx", "cy", "cz", "volume", "area", "v_eq"]
    assert list(t.adjacency_frame().columns) == ["cell_a", "cell_b", "shared_area"]
    for name in tv.__all__:
        obj = getattr(tv, name, None)
        if obj is None or name == "__version__":
            continue
        assert obj.__doc__ and obj.__doc__.strip(), name
    for name in dir(tv.Tissue):
        if not name.startswith("_"):
            assert getattr(tv.Tissue, name).__doc__, f"Tissue.{name} has no docstring"
