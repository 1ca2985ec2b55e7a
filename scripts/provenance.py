"""Which commit a result was produced at (imported by the scripts that write results/).

Every result JSON carries `commit` (the checked-out commit) and `dirty` (tracked files outside
results/ differed from it: the result may not be reproducible from the commit). The producing
scripts refuse a dirty tree unless given --allow-dirty, and then the result says so.
"""
import datetime
import subprocess
import sys


def _git(root, *args):
    """git's output (not stripped: porcelain lines start with a status column), None on failure."""
    r = subprocess.run(["git", "-C", root] + list(args), stdout=subprocess.PIPE,
                       stderr=subprocess.DEVNULL, text=True)
    return r.stdout if r.returncode == 0 else None


def commit_info(root):
    """{"commit": short hash or "unknown", "dirty": bool, "dirty_files": [...]}.

    Changes under results/ do not count: results are outputs, not inputs."""
    commit = (_git(root, "rev-parse", "--short=7", "HEAD") or "").strip() or "unknown"
    status = _git(root, "status", "--porcelain", "--untracked-files=no")
    files = []
    for line in (status or "").splitlines():
        path = line[3:].split(" -> ")[-1]
        if not path.startswith("results/"):
            files.append(path)
    return {"commit": commit, "dirty": bool(files) or commit == "unknown", "dirty_files": files}


def require_clean(root, allow_dirty, tool):
    """The commit info, or exit 2 if the tree is dirty and --allow-dirty was not given."""
    info = commit_info(root)
    if info["dirty"] and not allow_dirty:
        shown = ", ".join(info["dirty_files"][:8]) + (" ..." if len(info["dirty_files"]) > 8 else "")
        sys.stderr.write(
            "%s: the tree has uncommitted changes (%s); a result must come from a commit. "
            "Commit first, or pass --allow-dirty (the result then records dirty: true).\n"
            % (tool, shown or "not a git checkout"))
        sys.exit(2)
    return info


def stamp(doc, info):
    """Adds commit, dirty and date (UTC) to a result dict, in place; returns it."""
    doc["commit"] = info["commit"]
    doc["dirty"] = info["dirty"]
    if info["dirty"]:
        doc["dirty_files"] = info["dirty_files"]
    doc.setdefault("date", datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"))
    return doc


def load_renderer():
    """scripts/render_results as a module (it has no .py suffix)."""
    import importlib.machinery
    import importlib.util
    import os
    path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "render_results")
    loader = importlib.machinery.SourceFileLoader("render_results", path)
    spec = importlib.util.spec_from_loader("render_results", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


def render_committed(out_dir):
    """If out_dir is this checkout's results/, re-render every table of README.md and
    results/*.md (the ones built from several results, like README's headline, included)."""
    import os
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    if os.path.abspath(out_dir) == os.path.join(root, "results"):
        load_renderer().main([])


if __name__ == "__main__":
    # For shell scripts: `provenance.py TOOL [--allow-dirty]` exits 2 on a dirty tree (with the
    # message) unless --allow-dirty, else prints the commit.
    import os
    info = require_clean(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                         "--allow-dirty" in sys.argv[2:], sys.argv[1] if len(sys.argv) > 1 else "provenance")
    print(info["commit"] + ("-dirty" if info["dirty"] else ""))
