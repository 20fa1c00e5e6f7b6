"""``rotorloss equilibrium``: the relaxed hover after losing rotors."""

from .checks import MAX_LAMBDA, number, rotor_case

NAME = "equilibrium"
HELP = ("Solve the relaxed-hover equilibrium (paper eqs. 7-12) for a set of lost rotors, "
        "classify its stability and report the reduced attitude's controllability rank.")
EXAMPLE = "rotorloss equilibrium --failed 4 --sweep --plot out/"


def add_arguments(p):
    p.add_argument("--failed", default="4", metavar="LIST",
                   help="comma list of lost rotors 1-4, e.g. 4 or 2,4 or 2,3,4 (default 4)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--lambda", dest="lam", type=number(0.0, MAX_LAMBDA, lo_open=True),
                   default=None, metavar="L",
                   help=f"speed ratio lambda in (0, {MAX_LAMBDA:g}]: of the rotor opposite the "
                        "lost one "
                        "(one lost), or of the second rotor after the lost pair (two adjacent "
                        "lost); default: the lambda of minimum |w|")
    g.add_argument("--sweep", action="store_true",
                   help="sweep lambda (Figs. 9-11) and report the lambda of minimum |w|")
    p.add_argument("--plot", metavar="DIR", default=None,
                   help="with --sweep, write Figs. 9-11 as PNG into DIR (created if missing)")


def check(args, config, outputs):
    from .checks import Resolved
    r = Resolved(plot_target=None)
    case = r.case = rotor_case("--failed", args.failed, allow_none=False)
    if args.sweep and not case.needs_lambda:
        raise ValueError(f"--sweep needs one lost rotor or two adjacent lost rotors; "
                         f"rotors {case.label()} lost have no free speed ratio")
    if args.lam is not None and not case.needs_lambda:
        raise ValueError(f"--lambda is not used for the {case.kind.replace('_', ' ')} case "
                         f"(rotors {case.label()} lost); leave it out")
    if args.plot is not None:
        if not args.sweep:
            raise ValueError("--plot needs --sweep (it writes the sweep's Figs. 9-11)")
        r.plot_target = outputs.directory("--plot", args.plot)
    return r


def run(args, config, outputs, resolved):
    from ..controllability import reduced_linearization
    from ..equilibrium import (
        DEFAULT_LAMBDAS,
        minimum_rate_equilibrium,
        solve_equilibrium,
        sweep_lambda,
    )
    vp = config.vehicle
    case = resolved.case
    sweep = None
    if args.sweep:
        from .progress import progress_bar
        with progress_bar("lambda sweep", len(DEFAULT_LAMBDAS), args.quiet) as bar:
            sweep = sweep_lambda(case, vp, progress=bar)
        eq = minimum_rate_equilibrium(case, vp)
    else:
        eq = solve_equilibrium(case, vp, args.lam)
    out = eq.to_dict()
    try:
        lin = reduced_linearization(eq, vp, form="consistent")
        out["controllable_rank"] = lin.rank
        out["reduced_states"] = list(lin.states)
        out["reduced_inputs"] = list(lin.inputs)
    except ValueError as e:  # two adjacent rotors: no input map defined
        out["controllable_rank"] = None
        out["controllability_note"] = str(e)
    if sweep is not None:
        out["sweep"] = [{"lambda": s["lambda"], "omega_norm": s["omega_norm"],
                         "within_limits": s["within_limits"]} for s in sweep]
        out["lambda_min"] = eq.lam
        if args.plot:
            from ..plotting.equilibrium_figures import plot_lambda_sweep
            t = resolved.plot_target
            files = plot_lambda_sweep(sweep, eq.lam, outputs.stage(t), case.failed)
            out["files"] = [t.final_of(f) for f in files]
    return out


def format_human(r):
    f3 = lambda v: "(" + ", ".join(f"{x:.4g}" for x in v) + ")"  # noqa: E731
    lines = [
        f"rotors lost        {','.join(map(str, r['failed']))}",
        f"lambda             {'-' if r['lambda'] is None else format(r['lambda'], '.4f')}",
        f"n (vertical in B)  {f3(r['n'])}",
        f"omega_body [rad/s] {f3(r['omega_body'])}   |omega| = {r['omega_norm']:.3f}",
        f"rotor speeds [rad/s] {f3(r['rotor_speeds'])}",
        f"stability          {r['stability']} (open loop, linearised)",
        f"controllable rank  {r['controllable_rank']}"
        + (f" of {len(r['reduced_states'])} {tuple(r['reduced_states'])}"
           if r.get("reduced_states") else f"  ({r.get('controllability_note', '')})"),
    ]
    if "lambda_min" in r:
        lines.append(f"lambda_min         {r['lambda_min']:.4f} over {len(r['sweep'])} samples")
    for f in r.get("files", []):
        lines.append(f"wrote              {f}")
    return "\n".join(lines)
