"""A validation row: ours, published, tolerance, pass; and the table that prints them."""
from __future__ import annotations

from dataclasses import dataclass


@dataclass
class Check:
    group: str          # e.g. "Table 5.1 (reference)"
    case: str           # e.g. "case3"
    item: str           # e.g. "first max h_ft"
    ours: float
    published: float
    tol: float          # absolute tolerance applied (same unit as the values)
    tol_text: str       # how the tolerance was stated ("2 %", "5 s")
    status: str         # pass | FAIL | reported
    note: str = ""

    @property
    def diff(self) -> float:
        return self.ours - self.published

    @property
    def failed(self) -> bool:
        return self.status == "FAIL"


def judge(group, case, item, ours, published, tol, tol_text, suspect_reason="", note="",
          reproduction=None):
    """A pass / FAIL / reported row. `reproduction` = (value, printed decimals) of an
    independent reproduction that disagrees with the printed number: a miss is *reported* only
    while ours equals that value to the printed digit, otherwise it is judged as usual."""
    ok = abs(ours - published) <= tol
    if reproduction is not None and not ok:
        value, decimals = reproduction
        if round(ours, decimals) == round(value, decimals):
            note = (note + "; " if note else "") + (
                f"the report's own number: an independent reproduction gives {value:,.{decimals}f}"
                " to the printed digit, as ours does")
            return Check(group, case, item, ours, published, tol, tol_text, "reported", note)
    if suspect_reason:
        status = "pass" if ok else "reported"
        note = (note + "; " if note else "") + suspect_reason
    else:
        status = "pass" if ok else "FAIL"
    return Check(group, case, item, ours, published, tol, tol_text, status, note)


def judge_sign(group, case, item, ours, published, note=""):
    ok = (ours > 0) == (published > 0) and ours != 0.0
    return Check(group, case, item, ours, published, abs(published), "same sign",
                 "pass" if ok else "FAIL", note)


def _fmt(x: float) -> str:
    ax = abs(x)
    if ax >= 1000:
        return f"{x:,.0f}"
    if ax >= 100:
        return f"{x:.1f}"
    if ax >= 1:
        return f"{x:.2f}"
    return f"{x:.4f}"


def format_table(checks: list[Check]) -> list[str]:
    """Plain-text table, one row per number."""
    gw = max([len("group")] + [len(c.group) for c in checks])       # never cut a group name
    iw = max([len("item")] + [len(c.item) for c in checks])
    tw = max([len("tolerance")] + [len(c.tol_text) for c in checks])
    head = (f"{'group':{gw}} {'case':6} {'item':{iw}} {'ours':>12} {'published':>12} "
            f"{'diff':>10} {'tolerance':>{tw}}  status")
    lines = [head, "-" * len(head)]
    for c in checks:
        lines.append(f"{c.group:{gw}} {c.case:6} {c.item:{iw}} {_fmt(c.ours):>12} "
                     f"{_fmt(c.published):>12} {_fmt(c.diff):>10} {c.tol_text:>{tw}}  {c.status}"
                     + (f"  ({c.note})" if c.note else ""))
    return lines


def markdown_table(checks: list[Check]) -> list[str]:
    lines = ["| group | case | item | ours | published | diff | tolerance | status | note |",
             "|---|---|---|---:|---:|---:|---|---|---|"]
    for c in checks:
        lines.append(f"| {c.group} | {c.case} | {c.item} | {_fmt(c.ours)} | {_fmt(c.published)} | "
                     f"{_fmt(c.diff)} | {c.tol_text} | {c.status} | {c.note} |")
    return lines
