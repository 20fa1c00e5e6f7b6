"""``rotorloss openloop``: the open-loop studies of the paper (Figs. 2-8)."""

from pathlib import Path

from ..openloop import CASES

NAME = "openloop"
HELP = ("Simulate an open-loop case of the paper's section V.B - the Fig. 2 input profile "
        "or rotors lost from hover for 0.25 s - and write its figures (PNG) and trajectory (CSV).")
EXAMPLE = "rotorloss openloop --case rotor4 --out out/"


def add_arguments(p):
    p.add_argument("--case", required=True, choices=list(CASES),
                   help="profile (Figs. 2-4), rotor4 (Fig. 5), rotors24 (Fig. 6), "
                        "rotors34 (Fig. 7) or rotors234 (Fig. 8)")
    p.add_argument("--out", required=True, metavar="DIR",
                   help="directory for the PNGs and <case>.csv (created if missing)")


def check(args, config, outputs):
    from .checks import Resolved
    return Resolved(out_target=outputs.directory("--out", args.out))


def run(args, config, outputs, resolved):
    from ..openloop import simulate_case, summarize, write_csv
    t = resolved.out_target
    out = Path(outputs.stage(t))
    result = simulate_case(args.case, config)
    from ..plotting.openloop_figures import write_case_figures  # matplotlib only when needed
    files = [str(f) for f in write_case_figures(result, out)]
    csv = out / f"{args.case}.csv"
    write_csv(result, csv)
    files.append(str(csv))
    return {"case": args.case, "lost_rotors": list(result.lost_rotors),
            "files": [t.final_of(f) for f in files], "summary": summarize(result)}


def format_human(r):
    s = r["summary"]
    lost = ",".join(map(str, r["lost_rotors"])) or "none"
    lines = [
        f"case               {r['case']} (rotors lost: {lost})",
        f"final time [s]     {s['final_time_s']:.3f}",
        f"final roll  [deg]  {s['final_roll_deg']:.2f}",
        f"final pitch [deg]  {s['final_pitch_deg']:.2f}",
        f"final yaw   [deg]  {s['final_yaw_deg']:.2f}",
        f"max |roll|  [deg]  {s['max_abs_roll_deg']:.2f}",
        f"final altitude [m] {s['final_altitude_m']:.3f}",
    ]
    lines += [f"wrote              {f}" for f in r["files"]]
    return "\n".join(lines)
