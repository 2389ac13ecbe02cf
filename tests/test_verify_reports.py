"""`udoftt verify` writes a report only where asked, and says when it cannot draw the plots.

Run from anywhere, it must leave the current folder and the repository's tracked
docs/validation pages alone unless --report DIR is given. NESC case 1 alone (its reference
files copied to a temporary data folder) keeps these quick.
"""
from __future__ import annotations

import hashlib
import shutil
import sys
from pathlib import Path

from conftest import REPO as _REPO, udoftt
from sim_server.verify import nesc

DATA = Path(__file__).resolve().parent / "data" / "nesc"
REPO = Path(_REPO)


def _case1_data(tmp_path: Path) -> Path:
    folder = nesc.CASES[1][0]
    dst = tmp_path / "data" / folder
    shutil.copytree(DATA / folder, dst)
    return tmp_path / "data"


def _digest(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in sorted(folder.rglob("*")) if p.is_file()}


def test_verify_writes_nothing_unless_asked(tmp_path):
    data = _case1_data(tmp_path)
    work = tmp_path / "elsewhere"
    work.mkdir()
    tracked = _digest(REPO / "docs" / "validation")
    for cwd in (work, REPO):                         # from another folder and from the root
        p = udoftt("verify", "nesc", "--data", str(data), cwd=cwd)
        assert p.returncode == 0, p.stdout + p.stderr
        assert "wrote" not in p.stdout
    assert list(work.iterdir()) == []
    assert _digest(REPO / "docs" / "validation") == tracked
    # asked: the report goes to that folder, created if missing, and nowhere else
    out = tmp_path / "report" / "nesc"
    p = udoftt("verify", "nesc", "--data", str(data), "--report", str(out), "--no-plots",
               cwd=work)
    assert p.returncode == 0, p.stdout + p.stderr
    assert (out / "nesc.md").is_file() and f"wrote {out / 'nesc.md'}" in p.stdout
    assert list(work.iterdir()) == []
    assert _digest(REPO / "docs" / "validation") == tracked


def test_a_missing_matplotlib_is_said(tmp_path):
    import subprocess
    data = _case1_data(tmp_path)
    out = tmp_path / "report"
    # this interpreter without matplotlib: the import fails as it does where it is not installed
    code = ("import sys; sys.modules['matplotlib'] = None; "
            "from sim_server.cli.main import main; sys.exit(main(sys.argv[1:]))")
    p = subprocess.run([sys.executable, "-c", code, "verify", "nesc", "--data", str(data),
                        "--report", str(out)], capture_output=True, text=True, timeout=600,
                       cwd=REPO)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "matplotlib is not installed" in p.stderr
    md = (out / "nesc.md").read_text()
    assert "No plots: matplotlib is not installed" in md and "![case" not in md
    assert not list(out.glob("*.png"))


def test_the_printed_table_never_cuts_a_group_name():
    from sim_server.verify.checks import format_table, judge
    long = "Table 6.1 reference (report_12state, flag set)"
    rows = [judge(long, "s4", "first max v_ft_s", 22_913.0, 22_933.0, 10.0, "10 ft/s"),
            judge("Sec. short", "case3", "x", 1.0, 1.0, 0.1, "0.1")]
    lines = format_table(rows)
    assert lines[2].startswith(long + " ") and lines[2].rstrip().endswith("FAIL")
    assert lines[3].index("case3") == lines[2].index("s4")        # columns still line up
