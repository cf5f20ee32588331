"""Running one scene for the figure scripts, resumably. Stdlib only.

A folder whose summary.json says "ok" is done and not run again. A run that was killed before it
wrote summary.json (a session's end, SIGKILL, a reboot) or stopped by SIGINT/SIGTERM (status
"interrupted") and left a checkpoint is continued from its last checkpoint (`tissue.restart =
"continue"`, bit-identical to an uninterrupted run) into FOLDER.resume, then merged into FOLDER: the
later outputs moved in, series.csv cut at the checkpoint's time and the later rows appended,
summary.json last (with "resumed": where and when, and for an interrupted run "cpu_s_before", its
CPU so far; a killed run's is unknown). A continuation that was itself killed (FOLDER.resume left
without a summary.json, holding later checkpoints) is merged in first (salvage()), so the next one
starts from the latest checkpoint. A failed run is run again from its start.

Extended: an ok run that ended at its run.t_end without reaching its run.stop_cells, asked again
with a later run.t_end (in sets), is continued the same way from its last checkpoint (at that
t_end) to the new t_end; its scene.toml gets the new run.t_end and its "resumed" entry records
"extended_from" (the old t_end) and "cpu_s_before" (the CPU of the run so far).

Continued after a failure (CONTINUE_FAILED, grid.py --continue-failed): a failed run with a
checkpoint is continued the same way from its last checkpoint, typically by a binary that has
since fixed the cause; its "resumed" entry records "after_failure" (the error), "failed_at" (the
time it failed) and "cpu_s_before" (the failed run's CPU, which includes the stretch from that
checkpoint to the failure). Without it a failed run is run again from its start."""
import json
import os
import re
import shutil
import subprocess

# run.threads of every run (results do not depend on it: tests Threads.*); grid.py --threads sets it
THREADS = 1
# a failed run with a checkpoint is continued from it instead of run again (grid.py --continue-failed)
CONTINUE_FAILED = False
CHECKPOINT = re.compile(r"checkpoint_(\d{4,})\.tvc")
# written by the continued run for its own outputs only: merged, not moved
MERGED = ("scene.toml", "series.csv", "summary.json", "tissue.pvd", "topology_ops.csv")


def summary_of(folder):
    """The folder's summary.json, or None (absent or unreadable: the run never finished)."""
    try:
        with open(os.path.join(folder, "summary.json")) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def last_checkpoint(folder):
    """File name of the highest-numbered checkpoint_NNNN.tvc in folder, or None."""
    try:
        names = os.listdir(folder)
    except OSError:
        return None
    found = [(int(m.group(1)), n) for n in names if (m := CHECKPOINT.fullmatch(n))]
    return max(found)[1] if found else None


def checkpoint_time(path):
    """Model time of a checkpoint (its `time T` line, a C99 hex float or a decimal)."""
    with open(path) as f:
        for line in f:
            if line.startswith("time "):
                text = line.split()[1]
                try:
                    return float(text)
                except ValueError:
                    return float.fromhex(text)
    raise RuntimeError(f"{path}: no 'time' line (not a turingvertex checkpoint)")


def resumable(folder, summary):
    """Killed (no summary.json) or interrupted, with its scene.toml and a checkpoint to go on from."""
    if summary is not None and summary.get("status") != "interrupted":
        return False
    return os.path.exists(os.path.join(folder, "scene.toml")) and last_checkpoint(folder) is not None


def run(binary, scene, folder, sets):
    """Runs `binary run scene --out folder` (one thread, --set each of sets) unless folder already
    holds a run whose summary.json says "ok"; a killed or interrupted run is continued from its
    last checkpoint instead (with the scene it was started with: sets are then not applied again).
    Returns the run's summary. Raises RuntimeError, with the command's stderr, when the run left no
    summary.json."""
    s = summary_of(folder)
    if s is not None and s.get("status") == "ok":
        t_end = requested_t_end(sets)
        if extendable(folder, s, t_end):
            return extend(binary, folder, s, t_end)
        return s
    if resumable(folder, s):  # interrupted: its summary has the CPU so far; killed: unknown
        return resume(binary, folder, {"cpu_s_before": s.get("cpu_s")} if s is not None else None)
    if CONTINUE_FAILED and s is not None and s.get("status") == "failed" and s.get("last_checkpoint") \
            and os.path.exists(os.path.join(folder, s["last_checkpoint"])):
        return resume(binary, folder, {"after_failure": s.get("error", ""), "failed_at": s.get("t"),
                                       "cpu_s_before": s.get("cpu_s")})
    cmd = [binary, "run", scene, "--out", folder, "--overwrite", "--quiet", "--set", f"run.threads={THREADS}"]
    for kv in sets:
        cmd += ["--set", kv]
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    s = summary_of(folder)
    if s is None:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}, no summary.json: {r.stderr.strip()}")
    return s


def requested_t_end(sets):
    """The run.t_end that sets ask for (the last one), or None."""
    found = [kv.split("=", 1)[1] for kv in sets if kv.startswith("run.t_end=")]
    return float(found[-1]) if found else None


def extendable(folder, s, t_end):
    """An ok run that stopped at its t_end short of its stop size, asked for a later t_end, with
    its last checkpoint at the time it ended."""
    if t_end is None or s.get("stop") is not None or not s.get("last_checkpoint"):
        return False
    old = float(s.get("t_end", 0))
    eps = 1e-9 * max(1.0, abs(old))
    if not t_end > old + eps or abs(float(s.get("t", -1)) - old) > eps:
        return False
    ckpt = os.path.join(folder, s["last_checkpoint"])
    return os.path.exists(ckpt) and abs(checkpoint_time(ckpt) - old) <= eps


def set_scene_t_end(path, t_end):
    """Rewrites run.t_end in a resolved scene.toml (the [run] table the binary wrote)."""
    with open(path) as f:
        lines = f.read().splitlines()
    table, done = None, False
    for i, line in enumerate(lines):
        if m := re.fullmatch(r"\s*\[([^\]]+)\]\s*", line):
            table = m.group(1).strip()
        elif table == "run" and re.match(r"\s*t_end\s*=", line):
            lines[i], done = f"t_end = {t_end!r}", True
    if not done:
        raise RuntimeError(f"{path}: no run.t_end line to extend")
    tmp = path + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(tmp, path)


def extend(binary, folder, s, t_end):
    """Continues an ok run that ended at its t_end on to a later t_end (see the module's doc)."""
    set_scene_t_end(os.path.join(folder, "scene.toml"), t_end)
    return resume(binary, folder, {"extended_from": s["t_end"], "cpu_s_before": s.get("cpu_s")})


def resume(binary, folder, record=None):
    """Continues folder's run from its last checkpoint and merges the continuation into folder
    (record: more keys for its "resumed" entry)."""
    folder = os.path.normpath(folder)
    part = folder + ".resume"
    salvage(folder, part)
    ckpt = last_checkpoint(folder)
    t0 = checkpoint_time(os.path.join(folder, ckpt))
    cmd = [binary, "run", os.path.join(folder, "scene.toml"), "--out", part, "--overwrite", "--quiet",
           "--set", f"run.threads={THREADS}", "--set", "tissue.kind=checkpoint",
           "--set", f"tissue.path={os.path.join(folder, ckpt)}", "--set", "tissue.restart=continue"]
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    s = summary_of(part)
    if s is None:
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}, no summary.json: {r.stderr.strip()}")
    return merge(folder, part, ckpt, t0, s, record)


def salvage(folder, part):
    """A continuation killed before it wrote its summary.json (a session's end while FOLDER.resume
    ran) leaves later checkpoints there: they are merged into folder first (outputs moved in,
    series.csv joined), so that the next continuation starts from the latest checkpoint, not from
    folder's own. folder's summary.json keeps its status and CPU and gains a "resumed" entry with
    "killed": true and "wall_s_part" (the killed part's last wall_s; its CPU is unknown)."""
    if not os.path.isdir(part) or summary_of(part) is not None:
        return
    theirs, mine = last_checkpoint(part), last_checkpoint(folder)
    if theirs is None or mine is None:
        return
    t0 = checkpoint_time(os.path.join(folder, mine))
    if _before(checkpoint_time(os.path.join(part, theirs)), t0):
        return
    wall = None
    with open(os.path.join(part, "series.csv")) as f:
        lines = f.read().splitlines()
    cols = lines[0].split(",")
    if "wall_s" in cols and len(lines) > 1:
        wall = float(lines[-1].split(",")[cols.index("wall_s")])
    merge(folder, part, mine, t0, summary_of(folder) or {"status": "interrupted"},
          {"killed": True, "wall_s_part": wall})


def _before(t, t0):
    return t <= t0 + 1e-9 * max(1.0, abs(t0))


def merge(folder, part, ckpt, t0, s, record=None):
    """Moves part's outputs into folder, joins the series at t0, writes summary.json last (its
    "resumed" list: the folder's earlier entries, then this one)."""
    earlier = (summary_of(folder) or {}).get("resumed", [])
    kept, wall_before = [], None
    with open(os.path.join(folder, "series.csv")) as f:
        lines = f.read().splitlines()
    header, cols = lines[0], lines[0].split(",")
    for line in lines[1:]:
        row = dict(zip(cols, line.split(",")))
        if len(row) == len(cols) and _before(float(row["t"]), t0):
            kept.append(line)
            wall_before = float(row["wall_s"]) if "wall_s" in row else None
    with open(os.path.join(part, "series.csv")) as f:
        later = f.read().splitlines()
    if later[0] != header:
        raise RuntimeError(f"{part}/series.csv: its columns differ from {folder}/series.csv's; not merged")
    move_tree(part, folder)
    if os.path.exists(os.path.join(part, "topology_ops.csv")):  # reconnection.log: rows up to t0, then the part's
        join_rows(os.path.join(folder, "topology_ops.csv"), os.path.join(part, "topology_ops.csv"), t0)
    if os.path.exists(os.path.join(part, "tissue.pvd")):
        merge_pvd(os.path.join(folder, "tissue.pvd"), os.path.join(part, "tissue.pvd"), t0)
    tmp = os.path.join(folder, "series.csv.tmp")
    with open(tmp, "w") as f:
        f.write("\n".join([header] + kept + later[1:]) + "\n")
    os.replace(tmp, os.path.join(folder, "series.csv"))
    s = dict(s)
    s["resumed"] = earlier + [{"from": ckpt, "t": t0, "wall_s_before": wall_before, **(record or {})}]
    tmp = os.path.join(folder, "summary.json.tmp")
    with open(tmp, "w") as f:
        json.dump(s, f, indent=1)
        f.write("\n")
    os.replace(tmp, os.path.join(folder, "summary.json"))
    shutil.rmtree(part)
    return s


def join_rows(mine, later, t0):
    """A CSV with a leading t column (topology_ops.csv): mine's rows at t <= t0, then later's rows."""
    kept = []
    if os.path.exists(mine):
        with open(mine) as f:
            kept = [x for x in f.read().splitlines()[1:] if x and _before(float(x.split(",", 1)[0]), t0)]
    with open(later) as f:
        lines = f.read().splitlines()
    tmp = mine + ".tmp"
    with open(tmp, "w") as f:
        f.write("\n".join(lines[:1] + kept + lines[1:]) + "\n")
    os.replace(tmp, mine)


def move_tree(src, dst, top=True):
    """Moves src's files into dst (into its subfolders too, e.g. frames/), replacing files of the
    same name; at the top, not the files merge() joins."""
    for name in sorted(os.listdir(src)):
        a, b = os.path.join(src, name), os.path.join(dst, name)
        if top and name in MERGED or name.endswith(".tmp"):
            continue
        if os.path.isdir(a):
            os.makedirs(b, exist_ok=True)
            move_tree(a, b, False)
        else:
            os.replace(a, b)


def merge_pvd(mine, later, t0):
    """tissue.pvd: folder's DataSet lines up to t0, then the continuation's."""
    def datasets(path):
        if not os.path.exists(path):
            return [], []
        with open(path) as f:
            lines = f.read().splitlines()
        return lines, [x for x in lines if "<DataSet" in x]
    lines, first = datasets(mine)
    frame, second = datasets(later)
    stamp = re.compile(r'timestep="([^"]+)"')
    keep = [x for x in first if (m := stamp.search(x)) and _before(float(m.group(1)), t0)]
    head = [x for x in frame if "<DataSet" not in x]
    cut = next(i for i, x in enumerate(head) if "</Collection>" in x)
    with open(mine, "w") as f:
        f.write("\n".join(head[:cut] + keep + second + head[cut:]) + "\n")
