"""Scenes given from Python: a path, TOML text, or a dict, made into the TOML text the library's
scene parser reads (so every key is checked by the same schema as for the CLI)."""

import json
import math
import os


def _value(v, where):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        r = repr(v)  # shortest text that reads back to the same double
        return r if any(c in r for c in ".eE") else r + ".0"
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x, where) for x in v) + "]"
    if hasattr(v, "item"):  # numpy scalars
        return _value(v.item(), where)
    raise TypeError(f"scene: {where} has a value of type {type(v).__name__} (expected a number, text, bool or list)")


def _key(k):
    k = str(k)
    return k if k and all(c.isalnum() or c in "_-" for c in k) else json.dumps(k, ensure_ascii=False)


def _table(lines, path, d, where):
    lines.append("[" + ".".join(path) + "]")
    for k, v in d.items():
        if not isinstance(v, dict):
            lines.append(f"{_key(k)} = {_value(v, f'{where}.{k}')}")
    for k, v in d.items():
        if isinstance(v, dict):
            _table(lines, path + [_key(k)], v, f"{where}.{k}")


def dict_to_toml(scene):
    """TOML text of a scene dict: {section: {key: value, subsection: {...}}, 'stage': [{...}, ...]}.
    A section given as {} (or True) is present with its defaults, e.g. {'mechanics': {}}."""
    if not isinstance(scene, dict):
        raise TypeError("scene: expected a dict of sections")
    lines = []
    for name, body in scene.items():
        if name == "stage":
            stages = body if isinstance(body, (list, tuple)) else [body]
            for i, st in enumerate(stages):
                if not isinstance(st, dict):
                    raise TypeError(f"scene: stage {i} must be a dict (t, actions, set)")
                lines.append("[[stage]]")
                for k, v in st.items():
                    if isinstance(v, dict):
                        lines.append(f"[stage.{_key(k)}]")
                        for kk, vv in v.items():
                            lines.append(f"{_key(kk)} = {_value(vv, f'stage[{i}].{k}.{kk}')}")
                    else:
                        lines.append(f"{_key(k)} = {_value(v, f'stage[{i}].{k}')}")
            continue
        if body is True:
            body = {}
        if not isinstance(body, dict):
            raise TypeError(f"scene: section '{name}' must be a dict of keys (or {{}} for its defaults)")
        _table(lines, [_key(name)], body, str(name))
    return "\n".join(lines) + "\n"


def scene_text(scene):
    """The scene as (toml_text, source, path): `scene` is a path to a .toml file (str or
    os.PathLike), the word 'default' (the built-in default scene), TOML text, or a dict of
    sections (see dict_to_toml). `source` names it in error messages; `path` is the file or None.
    Relative paths inside a scene file (tissue.path, ...) are resolved as the CLI resolves them,
    from the current directory."""
    if isinstance(scene, dict):
        return dict_to_toml(scene), "<dict>", None
    if isinstance(scene, os.PathLike):
        scene = os.fspath(scene)
    if not isinstance(scene, str):
        raise TypeError(f"scene: expected a path, TOML text or a dict, got {type(scene).__name__}")
    if scene == "default":
        return None, "default", None
    looks_like_toml = "\n" in scene or "=" in scene or scene.lstrip().startswith("[")
    if not looks_like_toml:
        if not os.path.exists(scene):
            raise FileNotFoundError(f"{scene}: no such scene file")
        with open(scene, encoding="utf-8") as f:
            return f.read(), scene, scene
    return scene, "<string>", None
