"""tv.render: the library's OSMesa renderer into numpy, the same pixels as `turingvertex render`."""

import numpy as np
import pytest
from PIL import Image

import turingvertex as tv
from conftest import cli


def test_shape_dtype_and_content():
    t = tv.block(2, 2, 1)
    img = tv.render(t, color="id", size=(160, 120))
    assert img.shape == (120, 160, 3) and img.dtype == np.uint8
    # a white background with a drawn tissue: both white and non-white pixels
    white = (img == 255).all(axis=2)
    assert 0.05 < white.mean() < 0.98


def test_same_pixels_as_the_cli(small_run, tmp_path):
    ck = f"{small_run}/checkpoint_0003.tvc"
    png = tmp_path / "a.png"
    cli("render", ck, "--color", "activator", "--size", "200x150", "--range", "0,2", "-o", png, "--quiet")
    want = np.asarray(Image.open(png).convert("RGB"))
    got = tv.render(tv.load_tissue(ck), color="activator", size=(200, 150), range=(0, 2))
    np.testing.assert_array_equal(got, want)


def test_fields_values_and_options():
    t = tv.generate("sheet", 30, seed=1)
    vals = np.linspace(0, 1, t.num_cells)
    a = tv.render(t, color=vals, size=(120, 90), cmap="viridis", colorbar=False, edges=False)
    b = tv.render(t, color=vals[::-1].copy(), size=(120, 90), cmap="viridis", colorbar=False, edges=False)
    assert a.shape == (90, 120, 3) and not np.array_equal(a, b)
    i = tv.render(t, color="volume", view="internal", size=(120, 90), background=(0, 0, 0))
    assert (i[0, 0] == 0).all()  # the corner is background


def test_errors():
    t = tv.block(1, 1, 1)
    with pytest.raises(tv.InvalidInput, match="no cell field 'activator'.*available"):
        tv.render(t, color="activator", size=(40, 30))
    with pytest.raises(ValueError, match="external"):
        tv.render(t, view="sideways", size=(40, 30))
    with pytest.raises(ValueError, match="one per cell"):
        tv.render(t, color=[1.0, 2.0], size=(40, 30))
    with pytest.raises(ValueError, match="cmap"):
        tv.render(t, color="id", cmap="rainbow", size=(40, 30))
    with pytest.raises(TypeError, match="Tissue or a Simulation"):
        tv.render("x.obj")


def test_write_image(tmp_path):
    img = tv.render(tv.block(1, 1, 1), color="id", size=(64, 48))
    p = tmp_path / "x.png"
    tv.write_image(str(p), img)
    np.testing.assert_array_equal(np.asarray(Image.open(p).convert("RGB")), img)
    with pytest.raises(ValueError, match="tif"):
        tv.write_image(str(tmp_path / "x.tif"), img)
