"""Running one scene for the figure scripts, resumably. Stdlib only."""
import json
import os
import subprocess


def run(binary, scene, folder, sets):
    """Runs `binary run scene --out folder` (one thread, --set each of sets) unless folder already
    holds a run whose summary.json says "ok"; returns the run's summary. Raises RuntimeError, with
    the command's stderr, when the run left no summary.json."""
    summary = os.path.join(folder, "summary.json")
    if os.path.exists(summary):
        with open(summary) as f:
            s = json.load(f)
        if s.get("status") == "ok":
            return s
    cmd = [binary, "run", scene, "--out", folder, "--overwrite", "--quiet", "--set", "run.threads=1"]
    for kv in sets:
        cmd += ["--set", kv]
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    if not os.path.exists(summary):
        raise RuntimeError(f"{' '.join(cmd)}: exit {r.returncode}, no summary.json: {r.stderr.strip()}")
    with open(summary) as f:
        return json.load(f)
