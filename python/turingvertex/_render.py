"""tv.render: a tissue or a running simulation drawn off-screen to a numpy image."""

from . import _core


def render(
    obj,
    color="auto",
    view="external",
    size=(800, 600),
    *,
    cmap=None,
    range=None,
    camera_dir=None,
    camera_pos=None,
    target=None,
    up=None,
    zoom=1.0,
    ortho=False,
    fov=30.0,
    clip=None,
    background=None,
    edges=True,
    edge_width=1.5,
    colorbar=True,
    label=None,
    title="",
    time=None,
    supersample=1,
    msaa=4,
):
    """Draws a tissue with the library's OSMesa renderer (no display needed), as
    ``turingvertex render`` does, and returns the image as an (h, w, 3) uint8 numpy array.

    obj: a Tissue (load_tissue, generate, Run.checkpoint, ...) or a Simulation (its current
        tissue and concentrations; the time label defaults to its time).
    color: a field name — 'activator' (species A, rho = m/v), 'inhibitor', 'curvature', 'id',
        'parent', 'volume', a species name, or any of the tissue's `fields` — or one value per
        cell (array-like; NaN = no value). 'auto': activator when the tissue carries it, else its first species, else id.
    view: 'external' (the tissue surface) or 'internal' (cells cut away by the clip plane).
    size: (width, height) in pixels.
    cmap: 'white-red', 'viridis', 'cividis', 'magma', 'diverging' or 'categorical'
        (default: the field's own).
    range: (lo, hi) of the colour scale (default: the data's; symmetric for curvature). Fix it
        to compare frames.
    camera_dir, camera_pos, target, up: 3-vectors (camera_pos overrides camera_dir); zoom > 1
        magnifies; ortho for an orthographic projection; fov in degrees.
    clip: (px, py, pz, nx, ny, nz) for the internal view (cells whose centroid lies on the +n
        side are cut away).
    background: (r, g, b) in [0, 1]; edges / edge_width: face outlines; colorbar, label
        (UTF-8, e.g. 'ρ_A'), title, time ('t = ...' at the top left).
    supersample (1..16), msaa (1..64): anti-aliasing.

    Raises InvalidInput (a ValueError) for an unknown field or option, naming what is available.
    """
    tissue = obj
    if not isinstance(obj, _core.Tissue):
        if not hasattr(obj, "tissue"):
            raise TypeError(f"render: expected a Tissue or a Simulation, got {type(obj).__name__}")
        tissue = obj.tissue()
        if time is None:
            time = obj.time
    if time is None and tissue.time is not None:
        time = tissue.time
    try:
        w, h = size
    except (TypeError, ValueError):
        raise ValueError(f"render: size must be (width, height), got {size!r}") from None
    return _core._render(
        tissue,
        color,
        view,
        (int(w), int(h)),
        cmap,
        None if range is None else (float(range[0]), float(range[1])),
        _vec(camera_dir),
        _vec(camera_pos),
        _vec(target),
        _vec(up),
        float(zoom),
        bool(ortho),
        float(fov),
        None if clip is None else [float(x) for x in clip],
        None if background is None else [float(x) for x in background],
        bool(edges),
        float(edge_width),
        bool(colorbar),
        label,
        title,
        None if time is None else float(time),
        int(supersample),
        int(msaa),
    )


def _vec(v):
    return None if v is None else [float(x) for x in v]
