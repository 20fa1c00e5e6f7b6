"""Detection tables of in-flight campaigns, as Markdown, for
docs/reliability.md: the residual detector's delay (median and p95), its
isolation and false alarms per rotor set, and the recovery of the same case
ids flown with other detectors or without noise.

Run ``python -m rotorloss_drake.campaign.detection DIR [OTHER_DIR ...]``:
DIR is the residual-detection campaign, each OTHER_DIR one flown on the same
case ids (the oracle with noise, the oracle without)."""

import sys

import numpy as np

from .results import ResultStore
from .tables import _pct, _sets


def detection_table(rows) -> str:
    """Delay, isolation and false alarms by rotor set."""
    lines = ["| lost | cases | detection delay median | p95 | max | over 0.1 s | "
             "isolation correct | false alarms (cases) |",
             "|---|---:|---:|---:|---:|---:|---|---:|"]
    for s in _sets(rows) + [None]:
        sub = [r for r in rows if (s is None or r["failed"] == s) and r["outcome"] != "error"]
        d = np.array([r["detection_delay_s"] for r in sub
                      if r["detection_delay_s"] is not None])
        iso = sum(bool(r["isolation_correct"]) for r in sub)
        fa = sum(1 for r in sub if (r["false_alarms"] or 0) > 0)
        med, p95, mx = ((f"{1000 * np.median(d):.0f} ms", f"{1000 * np.percentile(d, 95):.0f} ms",
                         f"{1000 * np.max(d):.0f} ms") if len(d) else ("–", "–", "–"))
        slow = int(np.sum(d > 0.1))
        lines.append(f"| {s or 'all'} | {len(sub)} | {med} | {p95} | {mx} | {slow} | "
                     f"{_pct(iso, len(sub))} | {fa} |")
    return "\n".join(lines)


def detection_findings(rows) -> str:
    """Every case decided late (over 0.1 s), misisolated or with a false alarm."""
    lines = ["| case | lost | decided | declared faulty | delay | false alarms | outcome | "
             "speed at failure [m/s] | mass / inertia / thrust-coefficient scale |",
             "|---:|---|---|---|---:|---:|---|---:|---|"]
    for r in sorted(rows, key=lambda r: r["case_id"]):
        d = r["detection_delay_s"]
        if r["outcome"] == "error" or not ((d is not None and d > 0.1) or d is None or
                                           not r["isolation_correct"] or r["false_alarms"]):
            continue
        sp = r["speed_at_failure_m_s"]
        lines.append(
            f"| {r['case_id']} | {r['failed']} | {r['detected_rotors'] or 'none'} | "
            f"{r['detected_faulty'] or 'none'} | "
            f"{'–' if d is None else f'{1000 * d:.0f} ms'} | {r['false_alarms']} | "
            f"{r['outcome']} | {'–' if sp is None else f'{sp:.2f}'} | "
            f"{r['mass_scale']:.3f} / {r['inertia_scale']:.3f} / "
            f"{r['thrust_coefficient_scale']:.3f} |")
    return "\n".join(lines)


def recovery_table(named_rows) -> str:
    """Recovered per rotor set for each (label, rows), on the case ids all share."""
    ids = set.intersection(*[{r["case_id"] for r in rows} for _, rows in named_rows])
    by = [(label, {r["case_id"]: r for r in rows if r["case_id"] in ids})
          for label, rows in named_rows]
    sets = _sets(list(by[0][1].values()))
    lines = ["| lost | " + " | ".join(label for label, _ in by) + " |",
             "|---|" + "---|" * len(by)]
    for s in sets + [None]:
        cells = []
        for _, rows in by:
            sub = [r for r in rows.values() if s is None or r["failed"] == s]
            cells.append(_pct(sum(r["outcome"] == "recovered" for r in sub), len(sub)))
        lines.append(f"| {s or 'all'} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def differing_cases(named_rows) -> str:
    """Case ids whose outcome differs between the first campaign and the others."""
    base_label, base = named_rows[0]
    base = {r["case_id"]: r for r in base}
    lines = ["| case | lost | " + " | ".join(label for label, _ in named_rows) +
             " | speed at failure [m/s] | mass / inertia scale |", "|---:|---|" +
             "---|" * (len(named_rows) + 2)]
    others = [{r["case_id"]: r for r in rows} for _, rows in named_rows[1:]]
    for cid in sorted(base):
        if not all(cid in o for o in others):
            continue
        outs = [base[cid]["outcome"]] + [o[cid]["outcome"] for o in others]
        if len(set(outs)) > 1:
            r = base[cid]
            sp = r["speed_at_failure_m_s"]
            lines.append(f"| {cid} | {r['failed']} | " + " | ".join(outs) +
                         f" | {sp:.2f} | {r['mass_scale']:.3f} / {r['inertia_scale']:.3f} |"
                         if sp is not None else
                         f"| {cid} | {r['failed']} | " + " | ".join(outs) + " | – | – |")
    return "\n".join(lines)


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if not argv:
        print(__doc__)
        return 2
    named = [(d, ResultStore.reader(d).read_rows()) for d in argv]
    print(detection_table(named[0][1]))
    print()
    print(detection_findings(named[0][1]))
    if len(named) > 1:
        print()
        print(recovery_table(named))
        print()
        print(differing_cases(named))
    return 0


if __name__ == "__main__":
    sys.exit(main())
