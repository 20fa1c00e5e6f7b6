"""``rotorloss roa``: the certified region of attraction of a failure case."""

from .checks import number, seed_type

NAME = "roa"
HELP = ("Certify a region of attraction of a failure case's reduced-attitude loop about its "
        "relaxed hover (four rotors: the level hover): a polynomial model of the closed loop "
        "(Taylor expansion of the plant), V = x^T S x from the LQR's Riccati solution and the "
        "largest sublevel set V <= rho an SOS program certifies (open-source SDP solver), "
        "then fly states sampled inside it in the full closed loop.  --loop position: the "
        "position loop with its filter and integral action as well (20-21 coordinates, "
        "SCS), the set a planner.delta: certified FLY ends in.")
EXAMPLE = ("rotorloss roa --failed 4 --plot out/ --json\n"
           "  rotorloss roa --failed 4 --loop position --json")

MAX_SAMPLES = 10_000


def add_arguments(p):
    p.add_argument("--failed", default="", metavar="LIST",
                   help="comma list of lost rotors 1-4, e.g. 4, 2,4 or 2,3,4 (default: none, "
                        "the four-rotor hover; 'none' too)")
    p.add_argument("--samples", type=number(0, MAX_SAMPLES, integer=True), default=100,
                   metavar="N",
                   help=f"states inside the certified set flown in the full closed loop "
                        f"(default 100, at most {MAX_SAMPLES})")
    p.add_argument("--seed", type=seed_type(), default=0, metavar="N",
                   help="seed of the sampled states (default 0)")
    p.add_argument("--loop", choices=("attitude", "position"), default="attitude",
                   help="the reduced-attitude loop at the hover (default), or the position "
                        "loop around it (the planner's certified delta; docs/planning.md)")
    p.add_argument("--solver", choices=("Clarabel", "CSDP", "SCS"), default=None,
                   help="SDP solver of the SOS program (default Clarabel; SCS for --loop "
                        "position, where the interior-point solvers run out of memory)")
    p.add_argument("--order", type=number(1, 5, integer=True), default=3, metavar="K",
                   help="Taylor order of the polynomial model, 1-5 (default 3)")
    p.add_argument("--simulated", action="store_true",
                   help="also the largest levels whose sampled boundary states all converge "
                        "in the polynomial model and in the true reduced loop")
    p.add_argument("--plot", metavar="DIR", default=None,
                   help="write roa_<rotors>.png (the (n_x, n_y) slice: certified set against "
                        "sampled convergence) into DIR (created if missing)")


def check(args, config, outputs):
    from ..failure_cases import FailureCase
    from ..roa import available_solvers
    from .checks import Resolved, rotor_case
    r = Resolved(plot_target=None)
    text = args.failed.strip()
    r.case = FailureCase(()) if text.lower() in ("", "none") else rotor_case("--failed", text)
    if r.case.kind == "two_adjacent":
        from ..failure_cases import adjacent_refusal
        raise ValueError(f"--failed {args.failed}: "
                         f"{adjacent_refusal(r.case, 'the certificate (not built yet)')}")
    if args.solver is None:
        args.solver = "SCS" if args.loop == "position" else "Clarabel"
    if args.loop == "position":
        from ..roa.position import check_position_case
        for name in ("simulated", "plot"):
            if getattr(args, name) not in (None, False):
                raise ValueError(f"--{name}: for --loop attitude only")
        if args.order != 3:
            raise ValueError(f"--order {args.order}: --loop position is cubic (3) only")
        try:
            check_position_case(r.case, config)
        except ValueError as e:
            raise ValueError(f"--failed {args.failed or 'none'} --loop position: {e}") from None
        if args.solver != "SCS":
            raise ValueError(f"--solver {args.solver}: --loop position needs SCS (the "
                             "interior-point solvers need more than 24 GB for its 252 x 252 "
                             "Gram matrix)")
    if args.solver not in available_solvers():
        raise ValueError(f"--solver {args.solver}: not available in this pydrake (available: "
                         f"{', '.join(available_solvers()) or 'none'})")
    if args.plot is not None:
        r.plot_target = outputs.directory("--plot", args.plot)
    return r


def run(args, config, outputs, resolved):
    import os

    from ..roa import certify, slice_data
    from .progress import progress_bar
    if args.loop == "position":
        from ..roa.position_certify import certify_position
        with progress_bar("flights", args.samples, args.quiet) as bar:
            r = certify_position(resolved.case, config, solver=args.solver,
                                 samples=args.samples, seed=args.seed, progress=bar)
        return {"loop": "position", **r.to_dict()}
    with progress_bar("flights", args.samples, args.quiet) as bar:
        r = certify(resolved.case, config, solver=args.solver, order=args.order,
                    samples=args.samples, seed=args.seed, simulated=args.simulated,
                    progress=bar)
    out = {"loop": "attitude", **r.to_dict()}
    if args.plot:
        from ..plotting.roa_figures import plot_roa_slices
        t = resolved.plot_target
        name = "roa_" + ("none" if not r.failed else "_".join(map(str, r.failed))) + ".png"
        path = plot_roa_slices([slice_data(r, config)], os.path.join(outputs.stage(t), name))
        out["files"] = [t.final_of(path)]
    return out


def format_human(r):
    g = lambda v: "-" if v is None else f"{v:.4g}"  # noqa: E731
    s = r["sampled"]
    if r.get("loop") == "position":
        return "\n".join([
            f"rotors lost        {','.join(map(str, r['failed'])) or 'none'} (position loop)",
            f"coordinates        {', '.join(r['coordinates'])} (errors from the fixed point)",
            f"V = x^T S x        closed-loop Lyapunov solution (Q {r['lyapunov_q']}), "
            f"decay rate {r['decay_rate']:.3g} 1/s",
            f"certified level    rho = {g(r['level'])}  (SOS {g(r['level_sos'])}, caps "
            f"{g(r['level_caps'])} [{r['cap']}], saturation {g(r['level_saturation'])}: "
            f"limited by {r['limited_by']})",
            f"certified delta    {r['position_radius_m']:.4f} m from the set-point (the hover's "
            f"circle {r['circle_radius_m']:.4f} m)",
            f"solver             {r['solver']}, {r['solve_time_s']:.1f} s",
            f"sampled flights    {s['converged']} of {s['flown']} converged "
            f"({s['crashed']} crashed, {s['duration_s']:.1f} s each, full closed loop)",
        ] + ([f"note               {r['note']}"] if r.get("note") else []))
    lines = [
        f"rotors lost        {','.join(map(str, r['failed'])) or 'none'}",
        f"coordinates        {', '.join(r['coordinates'])} (errors from the hover)",
        f"V = x^T S x        from {r['lyapunov_source']}"
        + (f" (blend {r['lyapunov_blend']:g})" if r["lyapunov_blend"] else "")
        + f", decay rate {r['decay_rate']:.3g} 1/s",
        f"certified level    rho = {g(r['level'])}  (SOS {g(r['level_sos'])}, saturation "
        f"{g(r['level_saturation'])}: limited by {r['limited_by']})",
        f"ball radius        {g(r['ball_radius'])}  (equal-volume radius "
        f"{g(r['volume_radius'])})",
        f"solver             {r['solver']}, multiplier degree {r['multiplier_degree']}, "
        f"{r['solve_time_s']:.2f} s",
        f"sampled flights    {s['converged']} of {s['flown']} converged "
        f"({s['crashed']} crashed, {s['duration_s']:.1f} s each, full closed loop)",
    ]
    if r.get("level_simulated_reduced") is not None:
        lines.append(f"simulated levels   polynomial {g(r['level_simulated_polynomial'])}, "
                     f"reduced loop {g(r['level_simulated_reduced'])}")
    if r.get("note"):
        lines.append(f"note               {r['note']}")
    for f in r.get("files", []):
        lines.append(f"wrote              {f}")
    return "\n".join(lines)
